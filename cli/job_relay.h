// JobRelay: carries a job that runs away from its server (on a Slurm node) back to it over
// HTTP, with the job's own token. Lines are numbered from 0 and sent in batches the server
// acknowledges with the count it has taken, so a batch resent after a lost answer or a server
// restart is stored once. A checkpoint or model line's file is staged when the line arrives
// (the job may overwrite it later), uploaded in chunks, and the line then names the upload with
// its size and SHA-256 instead of a path. No lines for heartbeat_s: an empty batch, so the
// server knows the job is alive. Thread-safe: Add() from the job's reader thread, the rest from
// one sending thread.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "engine/status.h"
#include "server/jobs/slurm_protocol.h"

namespace httplib {
class Client;
}

namespace cli {

struct RelayOptions {
  std::string server_url;  // http://HOST:PORT
  int64_t job_id = 0;
  std::string token;
  std::string stage_dir;  // where artefact files wait for their upload
  double heartbeat_s = 1.0;
  size_t batch_bytes = 512 * 1024;  // below the server's request-body limit
  size_t chunk_bytes = 512 * 1024;
};

class JobRelay {
 public:
  explicit JobRelay(RelayOptions options);
  ~JobRelay();

  // One line of the job; heartbeats are dropped (the relay's batches are the heartbeat).
  void Add(const std::string& line);
  // A file the server prepared for the job, saved to `path` and checked against its SHA-256.
  engine::Status Download(const std::string& name, const std::string& path);

  enum class Sent {
    kNothing,  // nothing was due
    kSent,     // a batch (or a heartbeat) was taken
    kRetry,    // the server could not be reached or failed: try again later
    kRefused,  // the server refuses this job (wrong token, job ended): stop
  };
  // Sends one batch of what is pending, with `exit` once no line is left. `why` says what went
  // wrong on kRetry / kRefused.
  Sent SendOnce(const std::optional<server::RelayExit>& exit, std::string* why);
  bool all_sent() const;
  // Waits until a line is pending or `max_s` passed (what the sender does between batches, so a
  // line leaves as soon as it is written).
  void WaitForLines(double max_s);
  bool exit_delivered() const { return exit_delivered_; }
  // Seconds since the server last took a batch (or since the relay started).
  double seconds_since_contact() const;

 private:
  struct Pending {
    std::string line;
    std::string staged_path;  // checkpoint / model lines: the staged file to upload first
  };
  engine::StatusOr<std::string> Upload(int64_t line_no, Pending* p, std::string* why,
                                       bool* refused);

  RelayOptions options_;
  std::unique_ptr<httplib::Client> client_;
  mutable std::mutex mu_;
  std::condition_variable added_cv_;
  std::deque<Pending> pending_;  // guarded by mu_; front is line number `acked_`
  int64_t added_ = 0;            // guarded by mu_
  int64_t acked_ = 0;            // sending thread only
  bool exit_delivered_ = false;
  std::chrono::steady_clock::time_point last_contact_;
};

}  // namespace cli
