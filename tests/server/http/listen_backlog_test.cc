// The HTTP server's listen queue holds a burst of new connections. With httplib's backlog of 5,
// wrk's 64 connections overflowed it, and each overflowed one waited for a TCP retransmit
// (0.2-1 s: the p99 tail). Made deterministic by stopping the accepts: with the descriptor
// limit at the current count, the server's accept() fails (EMFILE, which httplib retries), so
// every connection has to wait in the kernel's queue, completed or not.
#include <algorithm>
#include <chrono>
#include <vector>

#include <arpa/inet.h>
#include <fcntl.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <unistd.h>

#include "server/http/http_server.h"

namespace server {
namespace {

constexpr int kBurst = 64;

// Connects every socket at once (non-blocking); returns how many handshakes completed within
// `wait_ms`.
int ConnectBurst(const std::vector<int>& fds, int port, int wait_ms) {
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<uint16_t>(port));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  std::vector<pollfd> pending;
  int connected = 0;
  for (int fd : fds) {
    fcntl(fd, F_SETFL, O_NONBLOCK);
    if (connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) == 0) {
      ++connected;
    } else if (errno == EINPROGRESS) {
      pending.push_back({fd, POLLOUT, 0});
    }
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(wait_ms);
  while (!pending.empty() && std::chrono::steady_clock::now() < deadline) {
    poll(pending.data(), pending.size(), 20);
    for (pollfd& p : pending) {
      if (p.revents == 0) continue;
      int error = 0;
      socklen_t len = sizeof(error);
      getsockopt(p.fd, SOL_SOCKET, SO_ERROR, &error, &len);
      connected += error == 0 ? 1 : 0;
      p.fd = -1;  // done
    }
    pending.erase(
        std::remove_if(pending.begin(), pending.end(), [](const pollfd& p) { return p.fd < 0; }),
        pending.end());
  }
  return connected;
}

TEST(ListenBacklog, ABurstOfConnectionsWaitsInTheQueueWhileNoneIsAccepted) {
  Route health;
  health.method = "GET";
  health.pattern = "/health";
  health.handler = [](const HttpRequest&, HttpResponse* res) { WriteJson(res, 200, "{}"); };
  HttpServerOptions options;
  options.port = 0;
  options.request_head_timeout_s = 0;  // the reaper's scan needs a descriptor too
  HttpServer http(options, {health});
  ASSERT_TRUE(http.Start().ok());

  std::vector<int> fds;
  for (int i = 0; i < kBurst; ++i) fds.push_back(socket(AF_INET, SOCK_STREAM, 0));
  rlimit saved{};
  getrlimit(RLIMIT_NOFILE, &saved);
  rlimit none_left = saved;
  none_left.rlim_cur = static_cast<rlim_t>(*std::max_element(fds.begin(), fds.end()) + 1);
  ASSERT_EQ(setrlimit(RLIMIT_NOFILE, &none_left), 0);
  // 500 ms: well under the 1 s a dropped SYN waits for its retransmit.
  const int connected = ConnectBurst(fds, http.port(), 500);
  setrlimit(RLIMIT_NOFILE, &saved);
  EXPECT_EQ(connected, kBurst) << "handshakes completed while the server accepted none";
  for (int fd : fds) close(fd);
  http.Stop();
}

}  // namespace
}  // namespace server
