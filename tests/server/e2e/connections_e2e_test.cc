// Clients that hold connections must not stall the API: a real `artiqn serve` with 256 idle
// keep-alive connections (each sent one request, then nothing, as dashboard tabs and proxies
// do) and 64 slowloris connections (a header byte now and then) still answers a new request at
// once; the idle ones are closed by the server after its keep-alive timeout, and its memory
// stays bounded. (Before: a fixed pool of 32 workers made the new request wait 5 s.)
#include <algorithm>
#include <chrono>
#include <fstream>
#include <string>
#include <vector>

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include "tests/server/e2e/e2e_util.h"
#include "tests/server/e2e/server_process.h"

namespace e2e {
namespace {

int Connect(int port) {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<uint16_t>(port));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0) {
    close(fd);
    return -1;
  }
  timeval tv{10, 0};  // no read in this test may hang it
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof(tv));
  return fd;
}

// Sends one keep-alive GET and reads its whole answer; true on a 200.
bool OneRequest(int fd) {
  const std::string req = "GET /api/v1/health HTTP/1.1\r\nHost: localhost\r\n\r\n";
  if (send(fd, req.data(), req.size(), MSG_NOSIGNAL) != static_cast<ssize_t>(req.size()))
    return false;
  std::string got;
  char buf[4096];
  for (;;) {
    const size_t head = got.find("\r\n\r\n");
    if (head != std::string::npos) {
      const size_t cl = got.find("Content-Length: ");
      const size_t length = cl == std::string::npos ? 0 : std::stoul(got.substr(cl + 16));
      if (got.size() >= head + 4 + length) return got.rfind("HTTP/1.1 200", 0) == 0;
    }
    const ssize_t n = recv(fd, buf, sizeof(buf), 0);
    if (n <= 0) return false;
    got.append(buf, static_cast<size_t>(n));
  }
}

double ResidentMb(pid_t pid) {
  std::ifstream status("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(status, line))
    if (line.rfind("VmRSS:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  return -1;
}

TEST(Connections, HeldConnectionsDoNotStallANewRequest) {
  ServerProcess server(MakeTempDir("artiqn_conn"));
  ASSERT_TRUE(server.Start()) << "see " << server.data_dir();
  const double rss_before_mb = ResidentMb(server.pid());
  std::vector<int> idle, slow;
  for (int i = 0; i < 256; ++i) {
    const int fd = Connect(server.http_port());
    ASSERT_GE(fd, 0);
    ASSERT_TRUE(OneRequest(fd)) << "connection " << i;
    idle.push_back(fd);
  }
  for (int i = 0; i < 64; ++i) {
    const int fd = Connect(server.http_port());
    ASSERT_GE(fd, 0);
    ASSERT_EQ(send(fd, "GET /api/v1/health HTTP/1.1\r\nHo", 31, MSG_NOSIGNAL), 31);
    slow.push_back(fd);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(200));

  // Five new requests on fresh connections: each answered at once, not after a keep-alive wait.
  std::vector<double> ms;
  for (int i = 0; i < 5; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    const int fd = Connect(server.http_port());
    ASSERT_TRUE(OneRequest(fd));
    ms.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    close(fd);
  }
  std::sort(ms.begin(), ms.end());
  EXPECT_LT(ms[2], 100.0) << "median of five new requests, ms; slowest " << ms.back();
  const double rss_mb = ResidentMb(server.pid());
  EXPECT_LT(rss_mb - rss_before_mb, 256.0) << "resident memory grew from " << rss_before_mb
                                           << " to " << rss_mb << " MB for 320 connections";

  // The idle keep-alive connections are closed by the server after its 5 s keep-alive timeout.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(9);
  int closed = 0;
  for (int fd : idle) {
    char c;
    const ssize_t n = recv(fd, &c, 1, 0);  // blocks until the server closes (or 10 s)
    closed += n == 0 ? 1 : 0;
    close(fd);
  }
  EXPECT_EQ(closed, 256);
  EXPECT_LT(std::chrono::steady_clock::now(), deadline);
  for (int fd : slow) close(fd);
}

}  // namespace
}  // namespace e2e
