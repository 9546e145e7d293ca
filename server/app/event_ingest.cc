#include "server/app/event_ingest.h"

#include <chrono>
#include <cstdio>
#include <utility>

namespace server {
namespace {
double UnixSeconds() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}
}  // namespace

EventIngest::EventIngest(RunStore* store, WsHub* hub, int flush_interval_ms, size_t batch_max)
    : store_(store), hub_(hub), flush_interval_ms_(flush_interval_ms), batch_max_(batch_max) {
  writer_ = std::thread([this] { WriterLoop(); });
}

EventIngest::~EventIngest() { Stop(); }

int64_t EventIngest::Push(int64_t run_id, std::string type, std::string data_json, EventRow row,
                          int64_t job_id, int64_t job_lines) {
  std::unique_lock<std::mutex> lock(mutex_);
  auto it = next_seq_.find(run_id);
  if (it == next_seq_.end()) {
    lock.unlock();  // the store has its own lock; do not hold ours across it
    engine::StatusOr<int64_t> last = store_->LastEventSeq(run_id);
    lock.lock();
    it = next_seq_.emplace(run_id, last.ok() ? *last : 0).first;
  }
  const int64_t seq = ++it->second;
  queue_.push_back({run_id, StoredEvent{seq, std::move(type), UnixSeconds(), std::move(data_json),
                                        std::move(row), job_id, job_lines}});
  ++pushed_;
  if (queue_.size() >= batch_max_) cv_.notify_one();
  return seq;
}

void EventIngest::Flush() {
  std::unique_lock<std::mutex> lock(mutex_);
  const int64_t target = pushed_;
  cv_.notify_one();
  flushed_cv_.wait(lock, [&] { return written_ >= target || stop_; });
}

void EventIngest::Stop() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (stop_) return;
    stop_ = true;
  }
  cv_.notify_one();
  if (writer_.joinable()) writer_.join();
}

void EventIngest::WriterLoop() {
  std::vector<Pending> batch;
  for (;;) {
    {
      std::unique_lock<std::mutex> lock(mutex_);
      cv_.wait_for(lock, std::chrono::milliseconds(flush_interval_ms_),
                   [&] { return stop_ || queue_.size() >= batch_max_ || written_ < pushed_; });
      batch.swap(queue_);
      if (batch.empty() && stop_) return;
    }
    if (!batch.empty()) WriteBatch(&batch);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      written_ += static_cast<int64_t>(batch.size());
    }
    flushed_cv_.notify_all();
    batch.clear();
  }
}

void EventIngest::WriteBatch(std::vector<Pending>* batch) {
  // Group by run, keeping each run's order; one transaction per run batch.
  std::map<int64_t, std::vector<StoredEvent>> by_run;
  for (Pending& p : *batch) by_run[p.run_id].push_back(std::move(p.event));
  for (auto& [run_id, events] : by_run) {
    const engine::Status s = store_->AppendEvents(run_id, events);
    if (!s.ok()) {
      failed_ += static_cast<int64_t>(events.size());
      std::fprintf(stderr, "artiqn serve: storing %zu events of run %lld failed: %s\n",
                   events.size(), static_cast<long long>(run_id), s.ToString().c_str());
      continue;  // not published either: what a client sees is what the store holds
    }
    stored_ += static_cast<int64_t>(events.size());
    if (hub_ == nullptr) continue;
    const std::string topic = "run:" + std::to_string(run_id);
    for (const StoredEvent& e : events) hub_->Publish(WsMessage{topic, e.seq, e.type, e.data_json});
  }
}

}  // namespace server
