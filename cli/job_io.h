// The I/O of a `run-job` child (see run_job_command.cc for the protocol): the one writer of the
// JSON-lines event stream, the heartbeat thread, the stdin command reader, and strict readers
// for spec fields. Shared by the train, eval and flight jobs.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/status.h"

namespace cli {

// The one writer of the event stream. Writes are whole lines under a lock.
class EventWriter {
 public:
  // Keeps a private copy of fd 1 for events and points fd 1 at stderr.
  bool Open();
  void Write(const nlohmann::json& event);
  // Writes the last event and ends the process at once, still holding the lock so no other
  // thread writes after it.
  [[noreturn]] void WriteAndExit(const nlohmann::json& event, int exit_code);

 private:
  void WriteLocked(const nlohmann::json& event);
  std::mutex mu_;
  int fd_ = -1;
};

double UnixSeconds();

// Writes {"type":"heartbeat"} every period_s until destroyed.
class Heartbeat {
 public:
  Heartbeat(EventWriter* out, double period_s);
  ~Heartbeat();

 private:
  std::mutex mu_;
  std::condition_variable cv_;
  bool stop_ = false;
  std::thread thread_;  // last: starts after the members it uses exist
};

// Reads JSON-line commands from stdin until destroyed (or EOF). {"op":"cancel"} sets *cancel;
// other ops go to the handler (set by the job once it is ready), which returns false for an op
// it does not know (answered with a warning). `on_eof` runs once when stdin closes: the server
// holds stdin open for the job's life, so EOF means the controlling process is gone.
class CommandReader {
 public:
  using Handler = std::function<bool(const nlohmann::json& command)>;
  CommandReader(EventWriter* out, std::atomic<bool>* cancel);
  ~CommandReader();
  void set_handler(Handler handler, std::function<void()> on_eof);

 private:
  void Loop();
  void Handle(const std::string& line);
  EventWriter* out_;
  std::atomic<bool>* cancel_;
  std::mutex handler_mu_;
  Handler handler_;
  std::function<void()> on_eof_;
  bool eof_ = false;
  std::atomic<bool> stop_{false};
  std::thread thread_;  // last: starts after the members it uses exist
};

// A stop requested by signal (SIGTERM/SIGINT) or by the cancel command.
struct StopFlag {
  std::atomic<bool> command{false};
  bool requested() const;
};

// The error event, and the same line on stderr (the runner quotes stderr's last line).
void ReportError(EventWriter* out, const engine::Status& status);

// ---- strict field readers: absent keys leave *out alone ----
engine::Status CheckKeys(const nlohmann::json& object, const std::vector<std::string>& allowed,
                         const std::string& prefix);
engine::Status ReadInt(const nlohmann::json& object, const std::string& key,
                       const std::string& prefix, int64_t lo, int64_t hi, int64_t* out);
engine::Status ReadString(const nlohmann::json& object, const std::string& key,
                          const std::string& prefix, std::string* out);

}  // namespace cli
