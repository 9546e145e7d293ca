// Clients that hold connections must not stall the API: a real `artiqn serve` with 256 idle
// keep-alive connections (each sent one request, then nothing, as dashboard tabs and proxies
// do) and 64 slowloris connections (a header byte now and then) still answers a new request at
// once; the idle ones are closed by the server after its keep-alive timeout, and its memory
// stays bounded. (Before: a fixed pool of 32 workers made the new request wait 5 s.) And the
// server closes both kinds by its request-head deadline (--request-head-timeout-s), while a
// slow but legal client, a client that keeps its connection busy and a long poll are served.
#include <algorithm>
#include <cerrno>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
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

const std::string kHealth = "GET /api/v1/health HTTP/1.1\r\nHost: localhost\r\n\r\n";

// Reads one whole answer; true on a 200.
bool ReadOk(int fd) {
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

// Sends one keep-alive GET and reads its whole answer; true on a 200.
bool OneRequest(int fd) {
  return send(fd, kHealth.data(), kHealth.size(), MSG_NOSIGNAL) ==
             static_cast<ssize_t>(kHealth.size()) &&
         ReadOk(fd);
}

double ResidentMb(pid_t pid) {
  std::ifstream status("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(status, line))
    if (line.rfind("VmRSS:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  return -1;
}

int OpenFds(pid_t pid) {
  const std::filesystem::path dir = "/proc/" + std::to_string(pid) + "/fd";
  return static_cast<int>(std::distance(std::filesystem::directory_iterator(dir), {}));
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

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// A connection the test holds and watches for the server's close.
struct Held {
  int fd;
  Clock::time_point since;  // when the server's deadline began: its accept or its last response
  bool trickles;            // a slowloris, sent a header byte every 250 ms
  double closed_after_s = -1;
};

int64_t ClosedByDeadline(const ServerProcess& server) {
  const Reply metrics = Call(*server.Client(), "GET", "/api/v1/metrics");
  const std::string key = "artiqn_http_connections_closed_total{reason=\"request_head_timeout\"} ";
  const size_t at = metrics.text.find(key);
  return at == std::string::npos ? -1 : std::stoll(metrics.text.substr(at + key.size()));
}

TEST(Connections, TheServerClosesSlowlorisAndIdleConnectionsByItsDeadline) {
  constexpr double kDeadlineS = 2;
  // httplib's keep-alive timeout far beyond the deadline: the deadline alone must close them.
  ServerProcess server(MakeTempDir("artiqn_conn_deadline"),
                       {"--request-head-timeout-s", "2", "--keep-alive-timeout-s", "60"});
  ASSERT_TRUE(server.Start()) << "see " << server.data_dir();
  const int fds_before = OpenFds(server.pid());
  std::vector<Held> held;
  for (int i = 0; i < 256; ++i) {
    const int fd = Connect(server.http_port());
    ASSERT_GE(fd, 0);
    ASSERT_TRUE(OneRequest(fd)) << "connection " << i;
    held.push_back({fd, Clock::now(), false});
  }
  for (int i = 0; i < 64; ++i) {
    const Clock::time_point before_accept = Clock::now();
    const int fd = Connect(server.http_port());
    ASSERT_GE(fd, 0);
    ASSERT_EQ(send(fd, "GET /api/v1/health HTTP/1.1\r\nX-Slow: ", 37, MSG_NOSIGNAL), 37);
    held.push_back({fd, before_accept, true});
  }

  // A long poll, busy for twice the deadline with nothing sent, must get its answer.
  auto client = server.Client();
  const Reply job = Call(*client, "POST", "/api/v1/jobs", TrainBody("held-busy", 100000000));
  ASSERT_EQ(job.status, 201) << job.text;
  const int64_t job_id = job.body["id"];
  Reply long_poll;
  double long_poll_s = 0;
  std::thread poller([&] {
    const Clock::time_point t0 = Clock::now();
    long_poll = Call(*server.Client(), "GET", "/api/v1/jobs/" + std::to_string(job_id) + "?wait=4");
    long_poll_s = SecondsSince(t0);
  });

  // A slow but legal client: its head in three parts 100 ms apart.
  const int legal = Connect(server.http_port());
  for (size_t part = 0; part < 3; ++part) {
    const std::string chunk = kHealth.substr(part * 16, part == 2 ? std::string::npos : 16);
    ASSERT_EQ(send(legal, chunk.data(), chunk.size(), MSG_NOSIGNAL),
              static_cast<ssize_t>(chunk.size()));
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  EXPECT_TRUE(ReadOk(legal)) << "a head in three parts is served";
  close(legal);

  // Watch the held ones close; meanwhile trickle the slowloris' headers and keep one client
  // busy with a request every 500 ms, each answer restarting its deadline.
  const int busy = Connect(server.http_port());
  const Clock::time_point watch_start = Clock::now();
  Clock::time_point last_trickle = watch_start, last_busy = watch_start;
  size_t open = held.size();
  bool busy_served = true;
  while (open > 0 && SecondsSince(watch_start) < kDeadlineS + 6) {
    std::vector<pollfd> fds;
    for (const Held& h : held)
      if (h.closed_after_s < 0) fds.push_back({h.fd, POLLIN, 0});
    poll(fds.data(), fds.size(), 50);
    for (const pollfd& p : fds) {
      if (p.revents == 0) continue;
      char buf[256];
      const ssize_t n = recv(p.fd, buf, sizeof(buf), MSG_DONTWAIT);
      if (n > 0 || (n < 0 && errno == EAGAIN)) continue;  // not a close
      for (Held& h : held)
        if (h.fd == p.fd) h.closed_after_s = SecondsSince(h.since);
      --open;
    }
    if (SecondsSince(last_trickle) > 0.25) {
      for (const Held& h : held)
        if (h.trickles && h.closed_after_s < 0) (void)send(h.fd, "a", 1, MSG_NOSIGNAL);
      last_trickle = Clock::now();
    }
    if (SecondsSince(last_busy) > 0.5) {
      busy_served = busy_served && OneRequest(busy);
      last_busy = Clock::now();
    }
  }
  EXPECT_EQ(open, 0u) << "held connections the server left open";
  double earliest = 1e9, latest = 0;
  for (const Held& h : held) {
    if (h.closed_after_s < 0) continue;
    earliest = std::min(earliest, h.closed_after_s);
    latest = std::max(latest, h.closed_after_s);
  }
  // Not before the deadline (less the time an answer takes to reach the client), and by the
  // deadline plus a scan (0.5 s) plus slack for a loaded machine.
  EXPECT_GT(earliest, kDeadlineS - 0.2);
  EXPECT_LT(latest, kDeadlineS + 0.5 + 2.5);
  EXPECT_TRUE(busy_served && OneRequest(busy)) << "a connection kept busy stays open";
  close(busy);
  poller.join();
  EXPECT_EQ(long_poll.status, 200) << long_poll.text;
  EXPECT_GT(long_poll_s, 3.5) << "the long poll waited its 4 s";
  EXPECT_EQ(ClosedByDeadline(server), 320);
  // The closed connections' resources went with them (the job's child holds a few pipes).
  EXPECT_LT(OpenFds(server.pid()), fds_before + 16);
  for (const Held& h : held) close(h.fd);

  EXPECT_EQ(Call(*client, "POST", "/api/v1/jobs/" + std::to_string(job_id) + "/cancel").status,
            202);
  EXPECT_EQ(WaitJob(*client, job_id, 30)["status"], "cancelled");
}

}  // namespace
}  // namespace e2e
