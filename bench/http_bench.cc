#include "bench/http_bench.h"

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include "bench/loopback.h"
#include "server/http/http_server.h"

namespace bench {
namespace {

using Clock = std::chrono::steady_clock;

constexpr double kTargetMs = 100.0;
const std::string kRequest = "GET /health HTTP/1.1\r\nHost: localhost\r\n\r\n";

double SecondsSince(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// One keep-alive GET and its whole answer (the route's body is small: one read is the head and
// the body); true on a 200.
bool OneRequest(int fd) {
  if (send(fd, kRequest.data(), kRequest.size(), MSG_NOSIGNAL) !=
      static_cast<ssize_t>(kRequest.size()))
    return false;
  std::string got;
  char buf[4096];
  while (got.find("\r\n\r\n") == std::string::npos || got.back() != '}') {
    const ssize_t n = recv(fd, buf, sizeof(buf), 0);
    if (n <= 0) return false;
    got.append(buf, static_cast<size_t>(n));
  }
  return got.rfind("HTTP/1.1 200", 0) == 0;
}

double ResidentMb() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line))
    if (line.rfind("VmRSS:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  return 0;
}

struct Held {
  int fd;
  Clock::time_point since;  // the server's deadline starts here: its accept or last response
  bool trickles;
  double closed_after_s = -1;
};

// Until every held connection is closed by the server (or deadline_s + 10 s): trickles the
// slowloris' heads and notes when each one closes.
void WatchCloses(std::vector<Held>* held, double deadline_s) {
  const Clock::time_point start = Clock::now();
  Clock::time_point last_trickle = start;
  size_t open = held->size();
  while (open > 0 && SecondsSince(start) < deadline_s + 10) {
    std::vector<pollfd> fds;
    std::vector<Held*> whose;
    for (Held& h : *held) {
      if (h.closed_after_s >= 0) continue;
      fds.push_back({h.fd, POLLIN, 0});
      whose.push_back(&h);
    }
    poll(fds.data(), fds.size(), 20);
    for (size_t i = 0; i < fds.size(); ++i) {
      if (fds[i].revents == 0) continue;
      char buf[256];
      const ssize_t n = recv(fds[i].fd, buf, sizeof(buf), MSG_DONTWAIT);
      if (n > 0 || (n < 0 && errno == EAGAIN)) continue;
      whose[i]->closed_after_s = SecondsSince(whose[i]->since);
      --open;
    }
    if (SecondsSince(last_trickle) > 0.25) {
      for (const Held& h : *held)
        if (h.trickles && h.closed_after_s < 0) (void)send(h.fd, "a", 1, MSG_NOSIGNAL);
      last_trickle = Clock::now();
    }
  }
}

}  // namespace

nlohmann::json BenchHeldConnections(int idle, int slowloris, double deadline_s) {
  nlohmann::json out = {{"http_held_idle", idle},
                        {"http_held_slowloris", slowloris},
                        {"http_held_deadline_s", deadline_s},
                        {"http_held_target_ms", kTargetMs}};
  server::HttpServerOptions options;
  options.port = 0;
  options.request_head_timeout_s = deadline_s;
  options.keep_alive_timeout_s = 600;  // the deadline alone closes the idle ones
  server::Route health;
  health.method = "GET";
  health.pattern = "/health";
  health.handler = [](const server::HttpRequest&, server::HttpResponse* res) {
    server::WriteJson(res, 200, R"({"status": "ok"})");
  };
  server::HttpServer http(options, {health});
  if (!http.Start().ok()) {
    out["http_held_error"] = "cannot start the HTTP server";
    return out;
  }
  const double rss_before_mb = ResidentMb();
  std::vector<Held> held;
  for (int i = 0; i < idle + slowloris; ++i) {
    const Clock::time_point before_accept = Clock::now();
    const int fd = ConnectLoopback(http.port(), 10);
    const bool trickles = i >= idle;
    const bool ok =
        fd >= 0 && (trickles ? send(fd, "GET /health HTTP/1.1\r\nX-Slow: ", 30, MSG_NOSIGNAL) == 30
                             : OneRequest(fd));
    if (!ok) {
      out["http_held_error"] = "held connection " + std::to_string(i) + " failed";
      if (fd >= 0) close(fd);
      for (const Held& h : held) close(h.fd);
      return out;
    }
    held.push_back({fd, trickles ? before_accept : Clock::now(), trickles});
  }

  std::vector<double> ms;
  for (int i = 0; i < 20; ++i) {
    const Clock::time_point t0 = Clock::now();
    const int fd = ConnectLoopback(http.port(), 10);
    const bool ok = fd >= 0 && OneRequest(fd);
    ms.push_back(ok ? SecondsSince(t0) * 1000 : 1e9);
    if (fd >= 0) close(fd);
  }
  std::sort(ms.begin(), ms.end());
  out["http_held_rss_growth_mb"] = ResidentMb() - rss_before_mb;

  WatchCloses(&held, deadline_s);
  double closed_min = 1e9, closed_max = 0;
  int left_open = 0;
  for (const Held& h : held) {
    close(h.fd);
    if (h.closed_after_s < 0) {
      ++left_open;
      continue;
    }
    closed_min = std::min(closed_min, h.closed_after_s);
    closed_max = std::max(closed_max, h.closed_after_s);
  }
  out["http_held_new_request_p50_ms"] = ms[ms.size() / 2];
  out["http_held_new_request_max_ms"] = ms.back();
  out["http_held_closed_min_s"] = closed_min;
  out["http_held_closed_max_s"] = closed_max;
  out["http_held_left_open"] = left_open;
  out["http_held_closed_by_deadline"] = http.stats().closed_request_head_timeout.load();
  out["http_held_ok"] =
      ms[ms.size() / 2] < kTargetMs && left_open == 0 && closed_max < deadline_s + 1.0;
  http.Stop();
  return out;
}

}  // namespace bench
