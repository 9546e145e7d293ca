// HttpServer: the REST API and the static dashboard on cpp-httplib (http_server.cc is the only
// includer of httplib.h). Routes come as one table; every handler runs inside a guard that turns
// a leaked exception into a logged 500 JSON error. Of web_dir, only what the dashboard loads is
// served (index.html, css/, js/, node_modules/uplot/dist/), with path traversal refused. Bodies
// above max_body_bytes get 413. Thread-safe after Start().
#pragma once

#include <atomic>
#include <memory>
#include <string>
#include <vector>

#include "engine/status.h"
#include "server/http/http_types.h"

namespace server {

struct HttpServerOptions {
  std::string host = "127.0.0.1";
  int port = 8080;      // 0 = pick a free port
  std::string web_dir;  // the dashboard's folder, "/" = its index.html; empty = no static files
  std::string token;    // when set, mutating routes need "Authorization: Bearer <token>"
  size_t max_body_bytes = 1 << 20;
  // From a connection's accept, or from the last response on it, to its next complete request
  // head; a connection over time is closed (slowloris, idle keep-alive). 0 = no deadline.
  double request_head_timeout_s = 10.0;
  // httplib's wait for the first byte of the next request on a kept-alive connection.
  int keep_alive_timeout_s = 5;
  // Connections the kernel queues until the server accepts them. httplib's own is 5: a burst of
  // new connections (a benchmark's start, a dashboard reload) overflowed it and waited for TCP
  // retransmits (0.2-1 s and more).
  int listen_backlog = 1024;
};

// Request counters for /metrics, filled by the server.
struct HttpStats {
  std::atomic<int64_t> requests{0};
  std::atomic<int64_t> errors_4xx{0}, errors_5xx{0};
  // Latency histogram buckets (seconds): <=0.001, 0.005, 0.01, 0.05, 0.1, 0.5, 1, +Inf.
  static constexpr int kBuckets = 8;
  std::atomic<int64_t> latency_buckets[kBuckets] = {};
  std::atomic<int64_t> latency_sum_us{0};
  // Connections the server closed because no complete request head came within
  // request_head_timeout_s.
  std::atomic<int64_t> closed_request_head_timeout{0};
};

class HttpServer {
 public:
  HttpServer(const HttpServerOptions& options, std::vector<Route> routes);
  ~HttpServer();
  engine::Status Start();  // binds, starts serving in the background, returns once listening
  void Stop();
  int port() const;
  const HttpStats& stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// {"error": {"code": ..., "message": ..., "field": ...}} with the HTTP status for the code.
void WriteError(HttpResponse* res, int http_status, const std::string& code,
                const std::string& message, const std::string& field = "");
// Maps an engine::Status to 400/404/409/422/500 and writes it.
void WriteStatus(HttpResponse* res, const engine::Status& status);
void WriteJson(HttpResponse* res, int http_status, const std::string& json_text);

}  // namespace server
