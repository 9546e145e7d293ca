#include "server/http/connection_reaper.h"

#include <algorithm>
#include <set>

#include <sys/socket.h>

#include "server/http/served_connections.h"

namespace server {

ConnectionReaper::ConnectionReaper(const ConnectionReaperOptions& options,
                                   std::atomic<int64_t>* closed)
    : options_(options), closed_(closed) {}

ConnectionReaper::~ConnectionReaper() { Stop(); }

double ConnectionReaper::scan_interval_s() const {
  // A quarter of the deadline keeps the lateness small against it; a scan a second at most
  // keeps the cost (a few syscalls per connection) negligible with a thousand connections.
  return std::clamp(options_.request_head_timeout_s / 4, 0.05, 1.0);
}

void ConnectionReaper::Start() {
  thread_ = std::thread([this] {
    const auto interval = std::chrono::duration<double>(scan_interval_s());
    std::unique_lock<std::mutex> lock(mutex_);
    while (!stop_cv_.wait_for(lock, interval, [this] { return stopping_; })) {
      lock.unlock();
      ReapOnce();
      lock.lock();
    }
  });
}

void ConnectionReaper::Stop() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  stop_cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void ConnectionReaper::RequestStarted(const std::string& peer) {
  std::lock_guard<std::mutex> lock(mutex_);
  busy_[peer] = Clock::now();
}

void ConnectionReaper::RequestFinished(const std::string& peer) {
  std::lock_guard<std::mutex> lock(mutex_);
  busy_.erase(peer);
}

int ConnectionReaper::ReapOnce() {
  const Clock::time_point scan_start = Clock::now();
  const auto timeout_ms = static_cast<int64_t>(options_.request_head_timeout_s * 1000);
  std::set<std::string> live;
  int reaped = 0;
  ForEachServedConnection(options_.local_port, [&](const ServedConnection& c) {
    live.insert(c.peer);
    if (c.ms_since_sent <= timeout_ms) return;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (busy_.count(c.peer) != 0) return;
    }
    if (shutdown(c.fd, SHUT_RDWR) != 0) return;
    ++reaped;
    closed_->fetch_add(1, std::memory_order_relaxed);  // now: its client may be looking
  });
  // httplib calls the logger after every response it starts, so marks pair up; should one not,
  // the mark of a connection gone since before this scan would exempt a later connection from
  // the same address and port.
  {
    std::lock_guard<std::mutex> lock(mutex_);
    for (auto it = busy_.begin(); it != busy_.end();)
      it = live.count(it->first) == 0 && it->second < scan_start ? busy_.erase(it) : std::next(it);
  }
  return reaped;
}

}  // namespace server
