// Clock: where the flight stack reads the time and waits for it. Real flights use RealClock(),
// std::chrono::steady_clock. Tests hand a SimClock to a SimDrone and a FlightSession instead:
// then the control period, the drone's physics, the session's watchdog and every timing limit
// run in simulated time, so a safety path (a stalled loop, a stale sensor, a lost controller)
// happens at the same simulated instant on every run, however loaded the machine is, and a
// simulated stall of any length takes no wall-clock time at all.
// Thread-safety: every member may be called from any thread.
#pragma once

#include <condition_variable>
#include <mutex>
#include <vector>

namespace hw {

class Clock {
 public:
  virtual ~Clock() = default;
  // Seconds on a monotonic scale whose origin is arbitrary but positive.
  virtual double Now() = 0;
  // Returns once Now() >= t_s (at once when it already is).
  virtual void SleepUntil(double t_s) = 0;
  void SleepFor(double dt_s) { SleepUntil(Now() + dt_s); }

  // A simulated clock may move only while no thread is busy in simulated work, or a thread's
  // computing would cost simulated time depending on how the OS schedules it. So every thread
  // that sleeps on the clock while another also does is counted: AddParticipant() before it
  // starts (called by the thread that starts it, so it is counted before it first runs) and
  // RemoveParticipant() once it will sleep on the clock no more. The real clock ignores both.
  virtual void AddParticipant() {}
  virtual void RemoveParticipant() {}
};

// The calling thread's part in a clock's time (AddParticipant() now, RemoveParticipant() at the
// end of the scope or at Leave(), whichever comes first).
class ClockParticipation {
 public:
  explicit ClockParticipation(Clock* clock) : clock_(clock) { clock_->AddParticipant(); }
  ~ClockParticipation() { Leave(); }
  ClockParticipation(const ClockParticipation&) = delete;
  ClockParticipation& operator=(const ClockParticipation&) = delete;
  void Leave() {
    if (clock_ != nullptr) clock_->RemoveParticipant();
    clock_ = nullptr;
  }

 private:
  Clock* clock_;
};

// The process's steady clock (stateless, shared): Now() is steady_clock in seconds, SleepUntil
// sleeps the calling thread.
Clock* RealClock();

// Simulated time that moves only when every participant sleeps in SleepUntil: it then jumps to
// the earliest deadline among the sleepers and wakes the ones due. Work between sleeps takes no
// simulated time. A thread that is not a participant may sleep on it when no participant is
// busy (a test's own thread driving a SimDrone alone, say).
class SimClock final : public Clock {
 public:
  // Starts at start_s, above zero so callers may keep 0 as "not yet".
  explicit SimClock(double start_s = 1000.0) : now_(start_s) {}

  double Now() override;
  void SleepUntil(double t_s) override;
  void AddParticipant() override;
  void RemoveParticipant() override;

 private:
  struct Sleeper {
    double until_s;
    bool woken = false;
  };
  // Jumps to the earliest sleeper's deadline and wakes every sleeper that is then due.
  void AdvanceLocked();

  std::mutex mutex_;
  std::condition_variable wake_;
  double now_;                      // guarded by mutex_
  int participants_ = 0;            // guarded by mutex_
  std::vector<Sleeper*> sleepers_;  // guarded by mutex_: the ones not yet woken
};

}  // namespace hw
