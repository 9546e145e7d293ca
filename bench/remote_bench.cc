#include "bench/remote_bench.h"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>

#include "bench/loopback.h"
#include "server/api/job_spec.h"
#include "server/app/server_app.h"

namespace bench {
namespace {

using Clock = std::chrono::steady_clock;
using nlohmann::json;

double SecondsSince(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

void WriteScript(const std::string& path, const std::string& body) {
  std::ofstream(path) << "#!/bin/sh\n" << body << "\n";
  chmod(path.c_str(), 0755);
}

// sbatch numbers its jobs and keeps each batch script (the bench reads the tokens from them);
// squeue and scontrol say every job runs.
void WriteFakeSlurm(const std::string& dir) {
  std::filesystem::create_directories(dir);
  WriteScript(dir + "/sbatch",
              "d=$(dirname \"$0\"); n=$(( $(cat \"$d/n\" 2>/dev/null || echo 0) + 1 ))\n"
              "echo $n > \"$d/n\"; cat > \"$d/script-$n\"; echo $n");
  WriteScript(dir + "/squeue",
              "while [ $# -gt 0 ]; do [ \"$1\" = -j ] && ids=\"$2\"; shift; done\n"
              "for i in $(echo \"$ids\" | tr , ' '); do echo \"$i|RUNNING|None\"; done");
  WriteScript(dir + "/scontrol", "echo \"JobId=$4 JobState=RUNNING Reason=None ExitCode=0:0\"");
  WriteScript(dir + "/scancel", "exit 0");
}

// job id -> token, from the batch scripts the fake sbatch kept.
std::map<int64_t, std::string> Tokens(const std::string& dir) {
  std::map<int64_t, std::string> out;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().filename().string().rfind("script-", 0) != 0) continue;
    std::ifstream in(entry.path());
    std::stringstream text;
    text << in.rdbuf();
    const std::string s = text.str();
    const size_t t = s.find("ARTIQN_JOB_TOKEN='");
    const size_t j = s.find(" --job ");
    if (t == std::string::npos || j == std::string::npos) continue;
    const std::string token = s.substr(t + 18, s.find('\'', t + 18) - t - 18);
    out[std::stoll(s.substr(j + 7))] = token;
  }
  return out;
}

// One training episode as run-job writes it (~400 bytes).
std::string EpisodeLine(int64_t episode) {
  return json{{"type", "episode"},   {"episode", episode},     {"frames", episode * 120},
              {"return", -12.5},     {"outcome", "timeout"},   {"steps", 120},
              {"alpha", 0.71},       {"epsilon", 0.2},         {"loss", 0.0312},
              {"stage", 1},          {"success_rate", 0.4},    {"collision_rate", 0.3},
              {"timeout_rate", 0.3}, {"frames_per_s", 950.0},  {"elapsed_s", 12.0},
              {"eta_s", 30.0},       {"start_level", nullptr}, {"unix_s", 1.7e9}}
      .dump();
}

std::string Batch(int64_t first, int lines) {
  json b = {{"first", first}, {"lines", json::array()}};
  for (int i = 0; i < lines; ++i) b["lines"].push_back(EpisodeLine(first + i + 1));
  return b.dump();
}

// A keep-alive HTTP/1.1 POST on a raw socket (httplib.h stays out of files near Eigen); true on
// a 200.
bool Post(int fd, const std::string& path, const std::string& token, const std::string& body) {
  const std::string head =
      "POST " + path + " HTTP/1.1\r\nHost: localhost\r\nAuthorization: Bearer " + token +
      "\r\nContent-Type: application/json\r\nContent-Length: " + std::to_string(body.size()) +
      "\r\n\r\n";
  const std::string request = head + body;
  size_t sent = 0;
  while (sent < request.size()) {
    const ssize_t n = send(fd, request.data() + sent, request.size() - sent, MSG_NOSIGNAL);
    if (n <= 0) return false;
    sent += static_cast<size_t>(n);
  }
  std::string got;
  char buf[4096];
  size_t body_at = std::string::npos, length = 0;
  for (;;) {
    const ssize_t n = recv(fd, buf, sizeof(buf), 0);
    if (n <= 0) return false;
    got.append(buf, static_cast<size_t>(n));
    if (body_at == std::string::npos && (body_at = got.find("\r\n\r\n")) != std::string::npos) {
      body_at += 4;
      const size_t cl = got.find("Content-Length: ");
      length = cl == std::string::npos ? 0 : std::stoul(got.substr(cl + 16));
    }
    if (body_at != std::string::npos && got.size() >= body_at + length) break;
  }
  return got.rfind("HTTP/1.1 200", 0) == 0;
}

std::vector<int64_t> LaunchJobs(server::ServerApp* app, int n, std::string* error) {
  std::vector<int64_t> ids;
  for (int i = 0; i < n; ++i) {
    engine::StatusOr<server::JobRequest> req = server::ParseJobRequest(
        R"({"kind": "train", "executor": "slurm", "config": {"frames": 1000}})");
    if (!req.ok()) {
      *error = req.status().ToString();
      return {};
    }
    engine::StatusOr<std::pair<int64_t, int64_t>> launched = app->Launch(*req);
    if (!launched.ok()) {
      *error = launched.status().ToString();
      return {};
    }
    ids.push_back(launched->first);
  }
  return ids;
}

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(q * static_cast<double>(v.size())))];
}

}  // namespace

json BenchRemoteIngest(int jobs, int batches, int lines_per_batch) {
  json out = {{"remote_ingest_jobs", jobs}};
  const std::string dir =
      (std::filesystem::temp_directory_path() / ("artiqn-remote-bench-" + std::to_string(getpid())))
          .string();
  std::filesystem::remove_all(dir);
  WriteFakeSlurm(dir + "/slurm");
  std::ofstream(dir + "/executor.json")
      << R"({"slurm": {"bin_dir": ")" << dir
      << R"(/slurm", "server_url": "http://127.0.0.1:1", "poll_s": 0.5}})";
  server::ServerOptions o;
  o.port = 0;
  o.ws_port = 0;
  o.data_dir = dir + "/data";
  o.migrations_dir = ARTIQN_MIGRATIONS_DIR;
  o.executor_config = dir + "/executor.json";
  o.heartbeat_timeout_s = 3600;
  std::string error;
  {
    server::ServerApp app(o);
    const engine::Status started = app.Start();
    if (!started.ok()) error = started.ToString();
    const std::vector<int64_t> http_jobs =
        error.empty() ? LaunchJobs(&app, jobs, &error) : std::vector<int64_t>{};
    const std::vector<int64_t> local_jobs =
        error.empty() ? LaunchJobs(&app, jobs, &error) : std::vector<int64_t>{};
    const std::map<int64_t, std::string> tokens = Tokens(dir + "/slurm");
    std::vector<std::string> bodies;
    bodies.reserve(static_cast<size_t>(batches));
    for (int b = 0; b < batches; ++b)
      bodies.push_back(Batch(static_cast<int64_t>(b) * lines_per_batch, lines_per_batch));
    const double events = static_cast<double>(jobs) * batches * lines_per_batch;
    if (error.empty()) {
      std::vector<std::vector<double>> latencies(http_jobs.size());
      std::vector<int> failures(http_jobs.size(), 0);
      const Clock::time_point t0 = Clock::now();
      std::vector<std::thread> threads;
      for (size_t i = 0; i < http_jobs.size(); ++i) {
        threads.emplace_back([&, i] {
          const int64_t job = http_jobs[i];
          const std::string path = "/api/v1/jobs/" + std::to_string(job) + "/lines";
          const int fd = ConnectLoopback(app.http_port(), 30);
          for (const std::string& body : bodies) {
            const Clock::time_point s = Clock::now();
            if (fd < 0 || !Post(fd, path, tokens.count(job) ? tokens.at(job) : "", body)) {
              ++failures[i];
              break;
            }
            latencies[i].push_back(SecondsSince(s) * 1000.0);
          }
          if (fd >= 0) close(fd);
        });
      }
      for (std::thread& t : threads) t.join();
      const double http_s = SecondsSince(t0);
      std::vector<double> all;
      for (const auto& l : latencies) all.insert(all.end(), l.begin(), l.end());
      const int failed = std::count_if(failures.begin(), failures.end(), [](int f) { return f; });
      if (failed > 0) error = std::to_string(failed) + " jobs' posts failed";

      // The same batches in-process, for as many other jobs at once.
      std::vector<std::vector<std::string>> lines(bodies.size());
      for (size_t b = 0; b < bodies.size(); ++b) {
        const json body = json::parse(bodies[b]);  // named: a range-for over a temporary's
        for (const json& l : body["lines"]) lines[b].push_back(l);  // part would dangle
      }
      const Clock::time_point t1 = Clock::now();
      threads.clear();
      std::vector<std::string> local_errors(local_jobs.size());
      for (size_t i = 0; i < local_jobs.size(); ++i) {
        threads.emplace_back([&, i] {
          for (size_t b = 0; b < lines.size(); ++b) {
            engine::StatusOr<int64_t> taken = app.IngestRemoteLines(
                local_jobs[i], static_cast<int64_t>(b) * lines_per_batch, lines[b], std::nullopt);
            if (!taken.ok()) {
              local_errors[i] = taken.status().ToString();
              break;
            }
          }
        });
      }
      for (std::thread& t : threads) t.join();
      for (const std::string& e : local_errors)
        if (!e.empty() && error.empty()) error = "in-process: " + e;
      const double local_s = SecondsSince(t1);
      out["remote_ingest_events"] = events;
      out["remote_ingest_events_per_s"] = events / http_s;
      out["remote_ingest_batch_p50_ms"] = Percentile(all, 0.5);
      out["remote_ingest_batch_p99_ms"] = Percentile(all, 0.99);
      out["remote_ingest_inprocess_events_per_s"] = events / local_s;
      out["remote_ingest_http_share"] = local_s / http_s;
    }
    app.Stop();
  }
  if (!error.empty()) out["remote_ingest_error"] = error;
  std::filesystem::remove_all(dir);
  return out;
}

}  // namespace bench
