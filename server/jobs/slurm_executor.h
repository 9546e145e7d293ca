// SlurmExecutor: jobs as Slurm batch jobs. Submit() is one `sbatch` of `artiqn remote-job`
// (slurm_protocol.h writes its command line and script); a watcher thread asks `squeue` every
// poll_s about every job it tracks, reports a job's start, and its end once Slurm says it ended
// (`scontrol show job` for the exit code and reason) and the job's last batch of lines is in (or
// end_grace_s passed). A running job from which nothing was heard for heartbeat_timeout_s is
// cancelled with `scancel` and failed with that reason. Shutdown() stops watching and leaves the
// Slurm jobs running: a restarted server Attach()es to them. Thread-safe; callbacks run on the
// watcher thread (or the caller's, for Cancel of a pending job), never under the lock.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "engine/status.h"
#include "server/jobs/job_protocol.h"
#include "server/jobs/run_command.h"
#include "server/jobs/slurm_protocol.h"

namespace server {

struct SlurmExecutorOptions {
  SlurmConfig config;
  double heartbeat_timeout_s = 30.0;
  double end_grace_s = 10.0;        // how long an ended job's last lines may take to arrive
  double command_timeout_s = 30.0;  // a Slurm command that takes longer is killed (and retried)
};

struct SlurmCallbacks {
  std::function<void(int64_t job_id, const std::string& slurm_id)> on_running;
  // A pending job's reason changed ("Resources", "Priority", "JobHeldUser", ...).
  std::function<void(int64_t job_id, const std::string& reason)> on_pending;
  std::function<void(int64_t job_id, job_protocol::JobStatus status, int exit_code,
                     const std::string& error)>
      on_finished;
};

class SlurmExecutor {
 public:
  // `run` defaults to RunCommand with options.command_timeout_s.
  SlurmExecutor(SlurmExecutorOptions options, SlurmCallbacks callbacks, CommandRunner run = {});
  ~SlurmExecutor();  // Shutdown()

  // sbatch; Slurm's job id, tracked from then on. The error says what sbatch said.
  engine::StatusOr<std::string> Submit(const SlurmSubmission& job);
  // A job an earlier server submitted; `running` when it was last seen running.
  void Attach(int64_t job_id, const std::string& slurm_id, bool running);
  // scancel. False when the job is not tracked (unknown or already ended).
  bool Cancel(int64_t job_id);
  // Something arrived from the job (a line, a heartbeat): it is alive, and running (reported
  // now when squeue had not shown it yet).
  void Heard(int64_t job_id);
  // The job's own account of its end, sent with its last lines.
  void RelayEnded(int64_t job_id, const RelayExit& exit);
  bool Tracks(int64_t job_id) const;
  int running_count() const;
  int queued_count() const;
  const SlurmConfig& config() const;
  void Shutdown();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace server
