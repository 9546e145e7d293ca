#include "server/http/elastic_pool.h"

#include <algorithm>
#include <chrono>
#include <thread>

namespace server {

ElasticPool::ElasticPool(const ElasticPoolOptions& options) : options_(options) {}

ElasticPool::~ElasticPool() { Shutdown(); }

void ElasticPool::Submit(std::function<void()> task) {
  std::unique_lock<std::mutex> lock(mutex_);
  if (stopping_) return;
  tasks_.push_back(std::move(task));
  // Every queued task beyond the idle threads gets a thread of its own, while the cap allows.
  const int waiting = static_cast<int>(tasks_.size());
  if (waiting > idle_ && threads_ < options_.max_threads) {
    ++threads_;
    peak_ = std::max<int64_t>(peak_, threads_);
    // Detached: a thread's end is counted under the lock, and Shutdown waits for the count.
    std::thread([this] { Work(); }).detach();
  } else {
    work_cv_.notify_one();
  }
}

void ElasticPool::Work() {
  std::unique_lock<std::mutex> lock(mutex_);
  const auto idle_exit = std::chrono::duration<double>(options_.idle_exit_s);
  for (;;) {
    ++idle_;
    const bool woke =
        work_cv_.wait_for(lock, idle_exit, [&] { return stopping_ || !tasks_.empty(); });
    --idle_;
    if (tasks_.empty() && (stopping_ || (!woke && threads_ > options_.min_threads))) break;
    if (tasks_.empty()) continue;
    std::function<void()> task = std::move(tasks_.front());
    tasks_.pop_front();
    lock.unlock();
    task();
    task = nullptr;  // the connection's state goes with its task, outside the lock
    lock.lock();
  }
  --threads_;
  done_cv_.notify_all();
}

void ElasticPool::Shutdown() {
  std::unique_lock<std::mutex> lock(mutex_);
  stopping_ = true;
  work_cv_.notify_all();
  done_cv_.wait(lock, [&] { return threads_ == 0; });
}

int ElasticPool::threads() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return threads_;
}

int ElasticPool::busy() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return threads_ - idle_;
}

int64_t ElasticPool::peak_threads() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return peak_;
}

}  // namespace server
