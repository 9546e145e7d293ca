// Helpers for the job runner tests: a recorder of every callback (with waits on conditions, never
// bare sleeps), temporary folders and small shell scripts that pose as `artiqn run-job`.
#pragma once

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "server/jobs/job_runner.h"
#include "tests/testutil/process.h"
#include "tests/testutil/temp_dir.h"
#include "tests/testutil/wait_until.h"

namespace server {
namespace testing_util {

struct Finished {
  std::string status;
  int exit_code = 0;
  std::string error;
};

// Records the callbacks of one runner. Thread-safe.
class Recorder {
 public:
  JobCallbacks Callbacks() {
    JobCallbacks c;
    c.on_started = [this](int64_t job, int64_t pid) {
      std::lock_guard<std::mutex> lock(mu_);
      if (finished_.count(job)) errors_.push_back("on_started after on_finished");
      pids_[job] = pid;
      order_.push_back("start " + std::to_string(job));
      ++running_;
      max_running_ = std::max(max_running_, running_);
      cv_.notify_all();
    };
    c.on_line = [this](int64_t job, const std::string& line) {
      std::lock_guard<std::mutex> lock(mu_);
      if (finished_.count(job)) errors_.push_back("on_line after on_finished");
      if (!pids_.count(job)) errors_.push_back("on_line before on_started");
      lines_[job].push_back(line);
      cv_.notify_all();
    };
    c.on_finished = [this](int64_t job, server::job_protocol::JobStatus status, int exit_code,
                           const std::string& error) {
      std::lock_guard<std::mutex> lock(mu_);
      if (finished_.count(job))
        errors_.push_back("on_finished twice for job " + std::to_string(job));
      finished_[job] = {server::job_protocol::JobStatusName(status), exit_code, error};
      order_.push_back("finish " + std::to_string(job));
      if (pids_.count(job)) --running_;
      cv_.notify_all();
    };
    return c;
  }

  // Waits until pred() (called under the recorder's lock) holds; false on timeout.
  bool WaitFor(const std::function<bool()>& pred, double timeout_s = 60.0) {
    std::unique_lock<std::mutex> lock(mu_);
    return cv_.wait_for(lock, std::chrono::duration<double>(timeout_s), pred);
  }
  bool WaitFinished(int64_t job, double timeout_s = 60.0) {
    return WaitFor([&] { return finished_.count(job) > 0; }, timeout_s);
  }
  bool WaitStarted(int64_t job, double timeout_s = 60.0) {
    return WaitFor([&] { return pids_.count(job) > 0; }, timeout_s);
  }
  // Waits for a line of the job whose JSON "type" is `type`.
  bool WaitLineType(int64_t job, const std::string& type, double timeout_s = 60.0) {
    return WaitFor([&] { return CountTypeLocked(job, type) > 0; }, timeout_s);
  }

  // Accessors (for use outside WaitFor).
  Finished finished(int64_t job) {
    std::lock_guard<std::mutex> lock(mu_);
    return finished_.count(job) ? finished_[job] : Finished{"<none>", 0, ""};
  }
  bool has_finished(int64_t job) {
    std::lock_guard<std::mutex> lock(mu_);
    return finished_.count(job) > 0;
  }
  bool has_started(int64_t job) {
    std::lock_guard<std::mutex> lock(mu_);
    return pids_.count(job) > 0;
  }
  int64_t pid(int64_t job) {
    std::lock_guard<std::mutex> lock(mu_);
    return pids_.count(job) ? pids_[job] : -1;
  }
  std::vector<std::string> lines(int64_t job) {
    std::lock_guard<std::mutex> lock(mu_);
    return lines_[job];
  }
  // The "type" of every line of the job that parses as a JSON object ("?" otherwise).
  std::vector<std::string> types(int64_t job) {
    std::lock_guard<std::mutex> lock(mu_);
    std::vector<std::string> out;
    for (const std::string& line : lines_[job]) out.push_back(TypeOf(line));
    return out;
  }
  std::vector<std::string> order() {
    std::lock_guard<std::mutex> lock(mu_);
    return order_;
  }
  int max_running() {
    std::lock_guard<std::mutex> lock(mu_);
    return max_running_;
  }
  std::vector<std::string> errors() {
    std::lock_guard<std::mutex> lock(mu_);
    return errors_;
  }
  static std::string TypeOf(const std::string& line) {
    const nlohmann::json j = nlohmann::json::parse(line, nullptr, false);
    if (!j.is_object() || !j.contains("type") || !j["type"].is_string()) return "?";
    return j["type"].get<std::string>();
  }

 private:
  int CountTypeLocked(int64_t job, const std::string& type) {
    int n = 0;
    for (const std::string& line : lines_[job]) n += TypeOf(line) == type;
    return n;
  }

  std::mutex mu_;
  std::condition_variable cv_;
  std::map<int64_t, int64_t> pids_;
  std::map<int64_t, std::vector<std::string>> lines_;
  std::map<int64_t, Finished> finished_;
  std::vector<std::string> order_;
  std::vector<std::string> errors_;
  int running_ = 0, max_running_ = 0;
};

using ::testutil::TempDir;  // a fresh folder, removed at the end of the test

// Writes an executable /bin/sh script; it is called as `script run-job --spec FILE [extra...]`.
inline std::string WriteScript(const std::string& dir, const std::string& name,
                               const std::string& body) {
  const std::string path = dir + "/" + name;
  std::ofstream(path) << "#!/bin/sh\n" << body << "\n";
  chmod(path.c_str(), 0755);
  return path;
}

// Polls pred() every 20 ms until it holds; false after timeout_s. For conditions nobody signals
// (the state of another process).
inline bool PollUntil(const std::function<bool()>& pred, double timeout_s = 30.0) {
  return ::testutil::WaitUntil(pred, timeout_s, /*poll_ms=*/20) >= 0.0;
}

inline int CountOpenFds() {
  int n = 0;
  for ([[maybe_unused]] const auto& entry : std::filesystem::directory_iterator("/proc/self/fd"))
    ++n;
  return n;
}

}  // namespace testing_util
}  // namespace server
