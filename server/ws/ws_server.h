// WsServer: the WebSocket endpoint (Boost.Beast, in ws_server.cc only) on its own port.
// ws://HOST:PORT/ws?topics=run:1,jobs&since=SEQ[&token=T]. One I/O thread serves every
// connection asynchronously: the hub wakes a connection when its client has a message, which is
// then written; a slow reader only fills its own hub queue. Disconnects are noticed by a read
// loop and keep-alive pings. The Origin header must be one of `allowed_origins` (or absent, for
// non-browser clients) or the upgrade is refused with 403. Upgrade errors are plain-text HTTP
// responses: 404 (path is not /ws), 426 (not a WebSocket upgrade), 403 (origin), 401 (token),
// 400 (topics or since). Thread-safe: Start() and Stop() from one owner thread.
#pragma once

#include <atomic>
#include <memory>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "engine/status.h"
#include "server/ws/ws_hub.h"

namespace server {

struct WsServerOptions {
  std::string host = "127.0.0.1";
  int port = 8081;                           // 0 = pick a free port (tests)
  std::vector<std::string> allowed_origins;  // e.g. "http://127.0.0.1:8080"
  std::string token;  // when not empty, clients must pass ?token= or Authorization: Bearer
  // Kernel send buffer per connection in bytes (0: the system's). Smaller makes a stalled
  // client show up sooner as a lag in its hub queue rather than as stale data in the kernel.
  int send_buffer_bytes = 0;
};

class WsServer {
 public:
  WsServer(const WsServerOptions& options, WsHub* hub);
  ~WsServer();  // Stop()
  // Binds and starts accepting; returns once listening. IoError when the address cannot be
  // bound; FailedPrecondition when already started.
  engine::Status Start();
  // Closes the listener and every connection (close code 1001, or abruptly after ~1 s for a
  // client that does not answer), removes their hub clients and joins the threads.
  void Stop();
  int port() const;                 // the bound port
  size_t connection_count() const;  // open connections, handshakes included

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// A minimal blocking WebSocket client (Beast, also in ws_server.cc) for benchmarks and tools.
// Not thread-safe: one thread uses an instance.
class WsClient {
 public:
  WsClient();
  ~WsClient();
  // Connects to ws://host:port<target>, e.g. target "/ws?topics=run:1"; `headers` are added to
  // the upgrade request (Origin, Authorization). IoError with the HTTP status when refused.
  engine::Status Connect(const std::string& host, int port, const std::string& target,
                         const std::vector<std::pair<std::string, std::string>>& headers = {});
  // Blocks until the next message arrives; IoError when the connection closes or fails.
  engine::Status Read(std::string* message);
  void Close();  // a normal close when still open; never throws

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace server
