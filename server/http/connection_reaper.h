// ConnectionReaper: shuts down HTTP connections whose request head does not arrive in time.
//
// httplib 0.11.4 guards a request head only with its per-read timeout, which every byte resets:
// a client sending a header byte a second (slowloris) holds its connection and its thread until
// the 8 KB header limit, for hours, and so can any number of them. The reaper gives each
// connection request_head_timeout_s, counted from its accept or from the server's last response
// on it, to deliver a complete request head. That bounds both the slowloris and the idle
// keep-alive connection (which httplib's keep-alive timeout also ends, when it is shorter).
//
// The clock is the kernel's (TCP_INFO's time since data was last sent on the socket, or since
// the accept), so the reaper keeps no time per connection. What the kernel cannot tell is that
// a request is being handled: a long poll sends nothing for minutes. So the server marks a
// connection busy from its complete request head to the end of its response (RequestStarted and
// RequestFinished, from httplib's pre-routing handler and logger, which run on the connection's
// thread, keyed by the peer's "address:port"), and a busy connection is never reaped.
// A connection over time is shutdown(), never close()d: its owning thread still holds the
// descriptor, reads the end of the stream at once and closes it as usual (see
// served_connections.h for why a reused descriptor number is never hit).
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <thread>

namespace server {

struct ConnectionReaperOptions {
  int local_port = 0;  // the HTTP server's port: whose connections to judge
  double request_head_timeout_s = 10.0;
};

class ConnectionReaper {
 public:
  // `closed` counts the connections shut down (HttpStats' counter); it must outlive the reaper.
  ConnectionReaper(const ConnectionReaperOptions& options, std::atomic<int64_t>* closed);
  ~ConnectionReaper();
  ConnectionReaper(const ConnectionReaper&) = delete;
  ConnectionReaper& operator=(const ConnectionReaper&) = delete;

  // A thread that reaps every scan_interval_s(); Stop ends it (the destructor too).
  void Start();
  void Stop();

  void RequestStarted(const std::string& peer);
  void RequestFinished(const std::string& peer);

  // One scan: shuts down the idle connections over time, returns how many. Start's thread calls
  // it; tests call it directly.
  int ReapOnce();

  // A connection is shut down at most this long after its deadline.
  double scan_interval_s() const;

 private:
  using Clock = std::chrono::steady_clock;

  const ConnectionReaperOptions options_;
  std::atomic<int64_t>* const closed_;
  std::mutex mutex_;
  std::condition_variable stop_cv_;
  bool stopping_ = false;
  std::map<std::string, Clock::time_point> busy_;  // peer -> when its request head arrived
  std::thread thread_;
};

}  // namespace server
