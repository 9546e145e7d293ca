// EventIngest: the path of every job event from a child's stdout to SQLite and the WebSocket.
// Push() assigns the run's next sequence number and queues the event; a writer thread stores
// queued events in batched transactions (every flush_interval_ms or batch_max events) and only
// then publishes them, so a client replaying `since=SEQ` from the store never misses one.
// Thread-safe.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "server/store/run_store.h"
#include "server/ws/ws_hub.h"

namespace server {

class EventIngest {
 public:
  EventIngest(RunStore* store, WsHub* hub, int flush_interval_ms = 20, size_t batch_max = 2000);
  ~EventIngest();  // flushes and stops

  // Queues one event (data_json a JSON object text; row what it adds to the store's tables).
  // Returns its seq.
  // job_id / job_lines: a remote job's line count to store with it (StoredEvent).
  int64_t Push(int64_t run_id, std::string type, std::string data_json, EventRow row = {},
               int64_t job_id = 0, int64_t job_lines = 0);
  // Stores and publishes everything queued so far before returning.
  void Flush();
  void Stop();
  int64_t stored_events() const { return stored_.load(); }
  int64_t failed_events() const { return failed_.load(); }

 private:
  struct Pending {
    int64_t run_id;
    StoredEvent event;
  };
  void WriterLoop();
  void WriteBatch(std::vector<Pending>* batch);

  RunStore* store_;
  WsHub* hub_;
  int flush_interval_ms_;
  size_t batch_max_;
  std::mutex mutex_;
  std::condition_variable cv_, flushed_cv_;
  std::vector<Pending> queue_;
  std::map<int64_t, int64_t> next_seq_;  // run -> last assigned seq
  int64_t pushed_ = 0, written_ = 0;     // for Flush()
  bool stop_ = false;
  std::atomic<int64_t> stored_{0}, failed_{0};
  std::thread writer_;
};

}  // namespace server
