// JobRunner: runs jobs as child processes (`artiqn run-job --spec FILE`), at most max_jobs at a
// time, the rest queued in order. It reads the child's stdout as JSON lines (events) and hands
// each line to the callbacks; it writes JSON-line commands to the child's stdin. A child that
// exits non-zero, dies by a signal, or stops sending anything (heartbeat) for heartbeat_timeout_s
// ends as failed with the reason; Cancel() sends SIGTERM (the child checkpoints and exits) and
// SIGKILL after cancel_grace_s. Nothing a child does can take the runner down. Thread-safe.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "engine/status.h"
#include "server/jobs/job_protocol.h"

namespace server {

struct JobLaunch {
  int64_t job_id = 0;
  int64_t run_id = 0;
  std::string spec_json;  // written to <work_dir>/job-<id>/spec.json for the child
};

struct JobRunnerOptions {
  std::string binary;    // path of the artiqn executable
  std::string work_dir;  // per-job folders live here
  int max_jobs = 1;
  double heartbeat_timeout_s = 30.0;
  double cancel_grace_s = 10.0;
  std::vector<std::string> extra_args;  // appended to the child's command line (tests)
};

struct JobCallbacks {
  std::function<void(int64_t job_id, int64_t pid)> on_started;
  std::function<void(int64_t job_id, const std::string& line)> on_line;  // one stdout line
  // status: kSucceeded, kFailed or kCancelled; error explains failed/cancelled. exit_code: the
  // child's exit status, 128 + N when a signal N ended it, -1 when it never ran (cancelled while
  // queued, could not start). Called exactly once per submitted job, after its last on_line; the
  // job holds its slot until on_finished returns. Callbacks run on runner threads, never under
  // the runner's lock (they may call Submit/Cancel/SendCommand, but not Shutdown).
  std::function<void(int64_t job_id, job_protocol::JobStatus status, int exit_code,
                     const std::string& error)>
      on_finished;
};

class JobRunner {
 public:
  JobRunner(const JobRunnerOptions& options, JobCallbacks callbacks);
  ~JobRunner();  // Shutdown()

  void Submit(const JobLaunch& launch);
  // Queued: removed and reported cancelled. Running: SIGTERM, then SIGKILL after the grace.
  // False when the job is unknown or already finished.
  bool Cancel(int64_t job_id);
  // Writes one line (a JSON command) to the running child's stdin. False if not running.
  bool SendCommand(int64_t job_id, const std::string& json_line);
  int running_count() const;
  int queued_count() const;
  std::string JobDir(int64_t job_id) const;
  // Cancels everything, waits for the children (up to the grace) and joins the threads.
  void Shutdown();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace server
