#include "cli/job_io.h"

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <iostream>

#include <fcntl.h>
#include <poll.h>
#include <unistd.h>

#include "cli/stop_signal.h"
#include "server/jobs/job_protocol.h"

namespace cli {

using nlohmann::json;
using server::job_protocol::EventType;
using server::job_protocol::EventTypeName;

namespace {
constexpr size_t kMaxCommandBytes = size_t{1} << 20;
}  // namespace

bool EventWriter::Open() {
  fd_ = fcntl(1, F_DUPFD_CLOEXEC, 3);
  if (fd_ < 0) return false;
  std::cout.flush();
  return dup2(2, 1) >= 0;
}

void EventWriter::Write(const json& event) {
  std::lock_guard<std::mutex> lock(mu_);
  WriteLocked(event);
}

void EventWriter::WriteAndExit(const json& event, int exit_code) {
  mu_.lock();
  WriteLocked(event);
  std::fflush(nullptr);
  _exit(exit_code);
}

void EventWriter::WriteLocked(const json& event) {
  const std::string line = event.dump(-1, ' ', false, json::error_handler_t::replace) + "\n";
  size_t written = 0;
  while (written < line.size()) {
    const ssize_t n = ::write(fd_, line.data() + written, line.size() - written);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return;  // the reader is gone; nothing sensible is left to do
    written += static_cast<size_t>(n);
  }
}

double UnixSeconds() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

Heartbeat::Heartbeat(EventWriter* out, double period_s)
    : thread_([this, out, period_s] {
        const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
            std::chrono::duration<double>(period_s));
        std::unique_lock<std::mutex> lock(mu_);
        while (!cv_.wait_for(lock, period, [this] { return stop_; })) {
          out->Write({{"type", EventTypeName(EventType::kHeartbeat)}, {"t", UnixSeconds()}});
        }
      }) {}

Heartbeat::~Heartbeat() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  thread_.join();
}

CommandReader::CommandReader(EventWriter* out, std::atomic<bool>* cancel)
    : out_(out), cancel_(cancel), thread_([this] { Loop(); }) {}

CommandReader::~CommandReader() {
  stop_ = true;
  thread_.join();
}

void CommandReader::set_handler(Handler handler, std::function<void()> on_eof) {
  std::lock_guard<std::mutex> lock(handler_mu_);
  handler_ = std::move(handler);
  on_eof_ = std::move(on_eof);
  if (eof_ && on_eof_) on_eof_();  // stdin closed before the job was ready
}

void CommandReader::Loop() {
  std::string buffer;
  char chunk[4096];
  auto at_eof = [this] {
    std::lock_guard<std::mutex> lock(handler_mu_);
    eof_ = true;
    if (on_eof_) on_eof_();
  };
  while (!stop_) {
    pollfd p{0, POLLIN, 0};
    const int r = poll(&p, 1, 100);
    if (r < 0 && errno == EINTR) continue;
    if (r < 0 || (r > 0 && (p.revents & POLLNVAL))) return at_eof();
    if (r == 0) continue;
    const ssize_t n = ::read(0, chunk, sizeof(chunk));
    if (n < 0 && (errno == EINTR || errno == EAGAIN)) continue;
    if (n <= 0) return at_eof();  // no more commands; not a cancel (a job may run detached)
    buffer.append(chunk, static_cast<size_t>(n));
    size_t start = 0;
    for (size_t pos = buffer.find('\n'); pos != std::string::npos; pos = buffer.find('\n', start)) {
      Handle(buffer.substr(start, pos - start));
      start = pos + 1;
    }
    buffer.erase(0, start);
    if (buffer.size() > kMaxCommandBytes) {
      out_->Write({{"type", EventTypeName(EventType::kWarning)},
                   {"message", "command line too long; dropped"}});
      buffer.clear();
    }
  }
}

void CommandReader::Handle(const std::string& line) {
  if (line.find_first_not_of(" \t\r") == std::string::npos) return;
  const json command = json::parse(line, nullptr, /*allow_exceptions=*/false);
  if (!command.is_object() || !command.contains("op") || !command["op"].is_string()) {
    out_->Write({{"type", EventTypeName(EventType::kWarning)},
                 {"message", "bad command (want {\"op\": ...}): " + line.substr(0, 200)}});
    return;
  }
  const std::string op = command["op"].get<std::string>();
  if (op == "cancel") {
    *cancel_ = true;
    return;
  }
  {
    std::lock_guard<std::mutex> lock(handler_mu_);
    if (handler_ && handler_(command)) return;
  }
  out_->Write({{"type", EventTypeName(EventType::kWarning)},
               {"message", "unknown op \"" + op.substr(0, 100) + "\""}});
}

bool StopFlag::requested() const { return command || StopRequested(); }

void ReportError(EventWriter* out, const engine::Status& status) {
  out->Write({{"type", EventTypeName(EventType::kError)},
              {"message", status.ToString()},
              {"field", status.field()}});
  std::cerr << "artiqn run-job: " << status.ToString() << std::endl;
}

engine::Status CheckKeys(const json& object, const std::vector<std::string>& allowed,
                         const std::string& prefix) {
  for (auto it = object.begin(); it != object.end(); ++it) {
    if (std::find(allowed.begin(), allowed.end(), it.key()) == allowed.end())
      return engine::Status::InvalidArgument(prefix + it.key(), "unknown key");
  }
  return engine::Status::Ok();
}

engine::Status ReadInt(const json& object, const std::string& key, const std::string& prefix,
                       int64_t lo, int64_t hi, int64_t* out) {
  if (!object.contains(key)) return engine::Status::Ok();
  const json& v = object[key];
  const std::string field = prefix + key;
  if (!v.is_number_integer()) return engine::Status::InvalidArgument(field, "must be an integer");
  if (v.is_number_unsigned() && v.get<uint64_t>() > static_cast<uint64_t>(hi))
    return engine::Status::InvalidArgument(field, "must be at most " + std::to_string(hi));
  const int64_t value = v.get<int64_t>();
  if (value < lo || value > hi) {
    return engine::Status::InvalidArgument(
        field, "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  }
  *out = value;
  return engine::Status::Ok();
}

engine::Status ReadString(const json& object, const std::string& key, const std::string& prefix,
                          std::string* out) {
  if (!object.contains(key)) return engine::Status::Ok();
  if (!object[key].is_string())
    return engine::Status::InvalidArgument(prefix + key, "must be a string");
  *out = object[key].get<std::string>();
  return engine::Status::Ok();
}

}  // namespace cli
