// ElasticPool: the HTTP server's workers. Every accepted connection is a task that holds its
// thread for as long as the client keeps the connection (keep-alive waits, long polls), so a
// fixed pool is stalled by a handful of idle clients. This pool gives each task an idle thread
// or a new one, up to max_threads at once (beyond that, tasks wait in order); threads idle for
// idle_exit_s end, down to min_threads. Thread-safe.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>

namespace server {

struct ElasticPoolOptions {
  int min_threads = 4;
  int max_threads = 1024;  // bounds memory: each thread is a stack and a connection
  double idle_exit_s = 30.0;
};

class ElasticPool {
 public:
  explicit ElasticPool(const ElasticPoolOptions& options);
  ~ElasticPool();
  ElasticPool(const ElasticPool&) = delete;
  ElasticPool& operator=(const ElasticPool&) = delete;

  void Submit(std::function<void()> task);
  // Runs the queued tasks, then waits for every thread to end. Submit after Shutdown is ignored.
  void Shutdown();

  int threads() const;  // alive now
  int busy() const;     // running a task now
  int64_t peak_threads() const;

 private:
  void Work();

  const ElasticPoolOptions options_;
  mutable std::mutex mutex_;
  std::condition_variable work_cv_, done_cv_;
  std::deque<std::function<void()>> tasks_;
  int threads_ = 0, idle_ = 0;
  int64_t peak_ = 0;
  bool stopping_ = false;
};

}  // namespace server
