// RunStore: runs, jobs, their events, metrics, episodes, trajectories, checkpoints, models and
// evaluation tables in SQLite, on top of Db. Every write that belongs together is one
// transaction, so a crash never leaves half a run behind. Thread-safe (Db serialises).
#pragma once

#include <atomic>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "engine/status.h"
#include "server/store/db.h"
#include "server/store/event_rows.h"

namespace server {

struct RunRecord {
  int64_t id = 0;
  std::string kind;  // train | eval | flight
  std::string name;
  std::string status;        // queued | running | succeeded | failed | cancelled | interrupted
  std::string outcome;       // flights only (reached | landed | collision | timeout | aborted)
  std::string config_json;   // the validated job config
  std::string summary_json;  // latest figures, "{}" until the first event
  std::string error;
  std::optional<int64_t> exit_code;
  std::optional<int64_t> parent_run;
  std::string build_rev;
  double progress = 0.0;
  std::string created_at, started_at, finished_at;  // ISO 8601 UTC, empty when not yet
  std::vector<std::string> tags;                    // sorted, no repeats
  std::string note;                                 // free text, "" when none
};

// What a researcher writes on a run; an absent field is left as it is.
struct RunAnnotation {
  std::optional<std::vector<std::string>> tags;  // replaces the run's tags
  std::optional<std::string> note;               // replaces the run's note
};
// At most kMaxRunTags tags of 1..kMaxTagChars characters [A-Za-z0-9._:+-], starting with a
// letter or digit (so they read the same in a URL, a shell and a CSV); a note of at most
// kMaxNoteBytes bytes without control characters other than newline and tab.
constexpr int kMaxRunTags = 16;
constexpr int kMaxTagChars = 40;
constexpr int kMaxNoteBytes = 4000;
// OK, or InvalidArgument naming the field ("tags[2]", "note") and the reason.
engine::Status ValidateRunAnnotation(const RunAnnotation& annotation);

struct JobRecord {
  int64_t id = 0;
  int64_t run_id = 0;
  std::string status;
  bool resume = false;
  std::optional<int64_t> pid, exit_code;
  std::string error;
  std::string created_at, started_at, finished_at;
  std::string executor = "local";  // local | slurm
  std::string external_id;         // the Slurm job id, once submitted
  int64_t lines_received = 0;      // lines taken from a remote job (run_store_remote.cc)
};

struct RunQuery {
  std::string kind, status;  // exact match when not empty
  std::string name;          // substring match when not empty (LIKE with escaping: the
                             // characters % _ \ match literally; ASCII case is ignored)
  std::string tag;           // runs carrying this tag, when not empty
  // Runs whose config names this model (its "model", "iqn" or "dqn": a run id given as digits,
  // or a "models/NAME.model" file), when not empty; and whose config "seed" is this, when set.
  std::string model;
  std::optional<int64_t> seed;
  int limit = 50;  // clamped to [1, 500]
  int offset = 0;  // negative counts as 0
};

// One event as a job emitted it; seq is per run, 1-based, strictly increasing.
struct StoredEvent {
  int64_t seq = 0;
  std::string type;
  double t = 0.0;         // unix seconds; <= 0 on append means "now"
  std::string data_json;  // a JSON object
  EventRow row;           // on append: what it adds to the other tables; not read back
  // On append, for a remote job's line: that job's lines_received becomes at least
  // job_lines in the same transaction (so a line is stored and counted together, or neither).
  int64_t job_id = 0, job_lines = 0;
};

struct MetricPoint {
  int64_t step = 0;
  double value = 0.0;
};

class RunStore {
 public:
  explicit RunStore(Db* db) : db_(db) {}

  // Every call returns NotFound for an unknown run or job id, InvalidArgument (naming the field)
  // for bad input, and the Db's errors otherwise.

  // A new run and its first job, both queued. Returns {run_id, job_id}. config_json must be a
  // JSON object; parent_run, when given, must exist.
  engine::StatusOr<std::pair<int64_t, int64_t>> CreateRun(const std::string& kind,
                                                          const std::string& name,
                                                          const std::string& config_json,
                                                          std::optional<int64_t> parent_run);
  // A further job of an existing run (resume). Returns the job id. The run becomes queued again
  // (its error, exit code and finished_at are cleared); FailedPrecondition while the run still
  // has a queued or running job.
  engine::StatusOr<int64_t> CreateJob(int64_t run_id, bool resume);

  engine::StatusOr<RunRecord> GetRun(int64_t id);
  // Runs matching the query, newest first, and the total count without paging.
  engine::StatusOr<std::pair<std::vector<RunRecord>, int64_t>> ListRuns(const RunQuery& query);
  engine::StatusOr<JobRecord> GetJob(int64_t id);
  engine::StatusOr<std::vector<JobRecord>> ListJobs(int limit);  // newest first, [1, 500]
  // The run's newest job (a resumed run has several). NotFound for an unknown run.
  engine::StatusOr<JobRecord> LatestJob(int64_t run_id);
  // Deletes a run and everything it owns. NotFound for an unknown id.
  engine::Status DeleteRun(int64_t id);
  // Sets the given fields of a run's annotation in one transaction (ValidateRunAnnotation first;
  // repeated tags count once). Allowed in any status.
  engine::Status AnnotateRun(int64_t run_id, const RunAnnotation& annotation);
  // Every tag in use with the number of runs carrying it, by tag.
  engine::StatusOr<std::vector<std::pair<std::string, int64_t>>> ListTags();

  // Status changes of a job and its run, in one transaction. Finished statuses set finished_at.
  // MarkJobRunning needs a queued job (sets pid (none when <= 0), started_at; the run's started_at
  // only the first time); FinishJob takes succeeded | failed | cancelled | interrupted for a queued
  // or running job and copies status, exit code, error and finished_at to the run. Other states:
  // FailedPrecondition.
  engine::Status MarkJobRunning(int64_t job_id, int64_t pid);
  engine::Status FinishJob(int64_t job_id, const std::string& status,
                           std::optional<int64_t> exit_code, const std::string& error);
  engine::Status SetRunOutcome(int64_t run_id, const std::string& outcome);
  engine::Status SetRunProgress(int64_t run_id, double progress, const std::string& summary_json);
  // Start-up recovery: runs and jobs left queued/running by a crash become interrupted (with
  // `reason`). Returns the affected run ids.
  // Runs and jobs of `keep_executor` (e.g. "slurm") that have an external id are left as they
  // are (they run on elsewhere; the server re-attaches to them).
  engine::StatusOr<std::vector<int64_t>> MarkInterrupted(const std::string& reason,
                                                         const std::string& keep_executor = "");

  // Remote jobs (run_store_remote.cc). SetJobExecutor on a queued job: its executor and the
  // SHA-256 (hex) of its bearer token. SetJobExternalId: the executor's id for it (Slurm's).
  // AdvanceLinesReceived: raises lines_received to `count` (never lowers it).
  // ActiveRemoteJobs: queued or running jobs of `executor` that have an external id.
  engine::Status SetJobExecutor(int64_t job_id, const std::string& executor,
                                const std::string& token_sha256);
  engine::Status SetJobExternalId(int64_t job_id, const std::string& external_id);
  engine::Status AdvanceLinesReceived(int64_t job_id, int64_t count);
  engine::StatusOr<std::string> JobTokenSha256(int64_t job_id);  // "" for a local job
  engine::StatusOr<std::vector<JobRecord>> ActiveRemoteJobs(const std::string& executor);

  // Appends events (one transaction for the whole batch: any error writes nothing) and the rows
  // each one's `row` adds (event_rows.h), with the event's data_json as the rows' data. seq must
  // be greater than LastEventSeq and increase within the batch, type must not be empty and
  // data_json must be a JSON object text (its shape is checked, it is not parsed again), else
  // InvalidArgument naming events[i].<field>; an evaluation trajectory whose episode is not
  // stored (earlier in the batch or before) is InvalidArgument naming events[i].data.episode.
  engine::Status AppendEvents(int64_t run_id, const std::vector<StoredEvent>& events);
  engine::StatusOr<int64_t> LastEventSeq(int64_t run_id);  // 0 when the run has no events
  // Events with seq > since_seq in seq order, at most limit (clamped to [1, 10000]).
  engine::StatusOr<std::vector<StoredEvent>> EventsSince(int64_t run_id, int64_t since_seq,
                                                         int limit);

  // The series `key` at steps > since, decimated to at most max_points (clamped to [2, 100000])
  // by buckets that keep each bucket's first, min and max points, plus the last point of the
  // series (so spikes and the newest value survive). Points come in step order, no step twice.
  engine::StatusOr<std::vector<MetricPoint>> Metrics(int64_t run_id, const std::string& key,
                                                     int64_t since, int max_points);
  engine::StatusOr<std::vector<std::string>> MetricKeys(int64_t run_id);
  // Episodes in idx order (limit clamped to [1, 10000]), each a JSON object: the event's data
  // with "idx", "agent", "n_obs", "return", "outcome", "steps", "nav_time_s", "mean_alpha" set
  // from the stored columns (null when absent).
  engine::StatusOr<std::vector<std::string>> Episodes(int64_t run_id, int limit, int offset);
  // The trajectory event's data object as received, for the episodes idx `episode`; NotFound
  // when none was stored.
  engine::StatusOr<std::string> Trajectory(int64_t run_id, int64_t episode);
  // The eval_row data objects as received: agents in the order they first appeared, then n_obs.
  engine::StatusOr<std::vector<std::string>> EvalRows(int64_t run_id);

  // A checkpoint per (run, frames), replaced when the same frames come again; header_json must be
  // a JSON object and bytes not empty. LatestCheckpoint: the one with the most frames (NotFound
  // if none), *frames set when not null. A model per run, replaced by PutModel.
  engine::Status PutCheckpoint(int64_t run_id, int64_t frames, const std::string& header_json,
                               const std::vector<uint8_t>& bytes);
  engine::StatusOr<std::vector<uint8_t>> LatestCheckpoint(int64_t run_id, int64_t* frames);
  engine::Status PutModel(int64_t run_id, const std::string& header_json,
                          const std::vector<uint8_t>& bytes);
  engine::StatusOr<std::vector<uint8_t>> GetModel(int64_t run_id);

  // The "jobs" topic: appends a status event and returns its seq (ids <= 0 are stored as NULL;
  // data_json must be a JSON object). JobEventsSince: seq > since_seq, limit in [1, 10000].
  engine::StatusOr<int64_t> AppendJobEvent(int64_t job_id, int64_t run_id, const std::string& type,
                                           const std::string& data_json);
  engine::StatusOr<std::vector<StoredEvent>> JobEventsSince(int64_t since_seq, int limit);

  // Grows after every change to runs or jobs, once that change is committed: a cheap validity key
  // for cached listings (a listing computed after reading version v is never newer than v's data
  // requires, and never older).
  uint64_t version() const { return version_.load(std::memory_order_acquire); }

 private:
  // Bumps the version when a mutating call returns (after its transaction committed).
  struct VersionBump {
    std::atomic<uint64_t>* version;
    ~VersionBump() { version->fetch_add(1, std::memory_order_acq_rel); }
  };
  Db* db_;
  std::atomic<uint64_t> version_{0};
};

// "2024-05-01T12:34:56.789Z": the current UTC time with milliseconds.
std::string NowIso8601();

}  // namespace server
