// What the server says to Slurm and reads back, as pure functions: the executor config
// (`artiqn serve --executor-config FILE`), the sbatch command line and batch script of one job,
// the lines of `squeue` and `scontrol show job`, and the mapping of Slurm's job states and
// reasons onto a run's status. No process is started here (slurm_executor.h does that).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "engine/status.h"
#include "server/jobs/job_protocol.h"

namespace server {

// The "slurm" object of the executor config file. Slurm's own environment (SLURM_CONF, ...) is
// the server's, passed through to the commands.
struct SlurmConfig {
  std::string bin_dir = "/usr/bin";  // where sbatch, squeue, scontrol and scancel are
  std::string server_url;            // how a job on a node reaches this server: http://HOST:PORT
  std::string partition, account;    // default partition / account ("" = Slurm's default)
  int cpus_per_task = 1;
  int mem_mb = 0;                        // 0 = the partition's default
  int time_limit_min = 0;                // 0 = the partition's default
  std::string artiqn_binary;             // artiqn on the nodes; "" = the server's own binary
  std::string node_tmp_dir = "/tmp";     // node-local scratch for each job's files and log
  std::vector<std::string> sbatch_args;  // appended as given, e.g. ["--qos=short"]
  double poll_s = 1.0;                   // how often squeue is asked
};

// A job's own request for resources ("resources" of a job or sweep body); unset fields take
// the executor config's.
struct SlurmResources {
  std::optional<int> cpus, mem_mb, time_limit_min;
  std::optional<std::string> partition, account;
};

inline constexpr int kMaxSlurmCpus = 1024;
inline constexpr int kMaxSlurmMemMb = 1 << 24;  // 16 TiB
inline constexpr int kMaxSlurmTimeMin = 60 * 24 * 365;

// {"slurm": {...}}: unknown keys, wrong types and bad values are InvalidArgument naming the
// field ("slurm.poll_s").
engine::StatusOr<SlurmConfig> ParseExecutorConfig(const std::string& json_text);
// {"cpus", "mem_mb", "time_limit_min", "partition", "account"}; errors name "resources.KEY".
engine::StatusOr<SlurmResources> ParseSlurmResources(const std::string& json_text);

struct SlurmSubmission {
  int64_t job_id = 0, run_id = 0;
  std::string spec_json;  // the run-job spec, one line of JSON
  std::string token;      // the job's bearer token
  std::string artiqn_binary;
  SlurmResources resources;
};

// "artiqn-run-7-job-9": the run id is in the job's name, so squeue shows what a job is.
std::string SlurmJobName(int64_t run_id, int64_t job_id);
// sbatch's argv (the batch script goes to its stdin).
std::vector<std::string> SbatchArgv(const SlurmConfig& config, const SlurmSubmission& job);
// A /bin/sh script that writes the spec into a fresh node-local folder and execs
// `artiqn remote-job`, the token in its environment (never on a command line).
std::string BatchScript(const SlurmConfig& config, const SlurmSubmission& job);
// The environment Slurm's commands run with, from the server's: Slurm's own variables
// (SLURM_*), PATH, HOME, USER, LOGNAME, SHELL, LANG, LC_*, TZ and TMPDIR, nothing else. sbatch
// passes it to the job (--export=ALL), so the admin token and the rest of the server's
// environment never reach a node; --export=NONE would instead load the user's login
// environment on the node, seconds per job (docs/slurm.md).
std::vector<std::string> SlurmEnvironment(const char* const* environ_entries);
// sbatch --parsable prints "ID" or "ID;CLUSTER".
engine::StatusOr<std::string> ParseSbatchOutput(const std::string& stdout_text);

// One job as Slurm reports it.
struct SlurmJobState {
  std::string id;
  std::string state;   // PENDING, RUNNING, COMPLETED, FAILED, CANCELLED, TIMEOUT, NODE_FAIL, ...
  std::string reason;  // "None", "Resources", "NonZeroExitCode", "JobLaunchFailure", ...
  std::optional<int> exit_status, exit_signal;  // scontrol's ExitCode=STATUS:SIGNAL
  std::optional<int> time_limit_min;
};

// `squeue -h -t all -o %i|%T|%r -j IDS` lines; lines that are not three fields are skipped.
std::vector<SlurmJobState> ParseSqueue(const std::string& stdout_text);
// `scontrol -o show job ID` (one line of KEY=VALUE). NotFound when Slurm no longer knows it.
engine::StatusOr<SlurmJobState> ParseScontrolJob(const std::string& stdout_text);

enum class SlurmPhase { kPending, kRunning, kEnded };
SlurmPhase PhaseOf(const std::string& state);

// The relay's own account of its end (the exit of run-job on the node), when it sent one.
struct RelayExit {
  int exit_code = 0;
  std::string error;
};

struct SlurmVerdict {
  job_protocol::JobStatus status = job_protocol::JobStatus::kFailed;
  int exit_code = -1;
  std::string error;  // why, in Slurm's words and the job's
};

// The run's end for a Slurm job in an ended state: COMPLETED is succeeded (unless the relay
// says otherwise), CANCELLED cancelled, every other end failed with Slurm's state and reason
// ("Slurm: TIMEOUT (the time limit of 1 min was reached)").
SlurmVerdict VerdictOf(const SlurmJobState& state, const std::optional<RelayExit>& relay,
                       bool cancel_requested);

}  // namespace server
