#include "hw/clock.h"

#include <algorithm>
#include <chrono>
#include <thread>

namespace hw {
namespace {

class SteadyClock final : public Clock {
 public:
  double Now() override {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch())
        .count();
  }
  void SleepUntil(double t_s) override {
    const double dt = t_s - Now();
    if (dt > 0) std::this_thread::sleep_for(std::chrono::duration<double>(dt));
  }
};

}  // namespace

Clock* RealClock() {
  static SteadyClock clock;
  return &clock;
}

double SimClock::Now() {
  std::lock_guard<std::mutex> lock(mutex_);
  return now_;
}

void SimClock::SleepUntil(double t_s) {
  std::unique_lock<std::mutex> lock(mutex_);
  if (!(t_s > now_)) return;
  Sleeper me{t_s};
  sleepers_.push_back(&me);
  while (!me.woken) {
    // Woken sleepers have left sleepers_, so they count as busy until they sleep again.
    if (static_cast<int>(sleepers_.size()) >= participants_) {
      AdvanceLocked();
    } else {
      wake_.wait(lock);
    }
  }
}

void SimClock::AddParticipant() {
  std::lock_guard<std::mutex> lock(mutex_);
  ++participants_;
}

void SimClock::RemoveParticipant() {
  std::lock_guard<std::mutex> lock(mutex_);
  --participants_;
  wake_.notify_all();  // the sleepers may be all that is left: one of them moves the time on
}

void SimClock::AdvanceLocked() {
  double next = sleepers_.front()->until_s;
  for (const Sleeper* s : sleepers_) next = std::min(next, s->until_s);
  now_ = std::max(now_, next);
  std::vector<Sleeper*> waiting;
  for (Sleeper* s : sleepers_) {
    if (s->until_s <= now_) {
      s->woken = true;
    } else {
      waiting.push_back(s);
    }
  }
  sleepers_.swap(waiting);
  wake_.notify_all();
}

}  // namespace hw
