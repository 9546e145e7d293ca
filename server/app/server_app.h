// ServerApp: `artiqn serve` assembled. Opens and migrates the database, marks runs left
// running by a crash as interrupted, starts the job runner, the event ingest, the WebSocket
// server and the HTTP API, and connects them: job lines -> store -> WebSocket; job status ->
// store + "jobs" topic. Long-lived objects are built here and passed down; no globals.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "server/api/job_spec.h"
#include "server/api/sweep_spec.h"
#include "server/app/event_ingest.h"
#include "server/app/server_options.h"
#include "server/http/http_server.h"
#include "server/jobs/job_event.h"
#include "server/jobs/job_runner.h"
#include "server/jobs/slurm_executor.h"
#include "server/store/db.h"
#include "server/store/run_store.h"
#include "server/store/scenario_store.h"
#include "server/store/sweep_store.h"
#include "server/ws/ws_hub.h"
#include "server/ws/ws_server.h"

namespace server {

class ServerApp {
 public:
  explicit ServerApp(ServerOptions options);
  ~ServerApp();

  engine::Status Start();  // Open(), then the HTTP and WebSocket servers
  // The database, the store, the event ingest and the job runner, without any socket: what the
  // routes need (ApiRoutes(this) can then be driven directly, as the route tests do).
  engine::Status Open();
  void Stop();
  int http_port() const;
  int ws_port() const;

  // Job control used by the routes.
  engine::StatusOr<std::pair<int64_t, int64_t>> Launch(const JobRequest& request);  // {job, run}
  engine::StatusOr<int64_t> Resume(int64_t run_id);                                 // new job id
  engine::Status Cancel(int64_t job_id);
  // Every point of a planned sweep as its own job, in order; returns the sweep's id. A point
  // that cannot launch (a model it names is missing) cancels the points before it and deletes
  // the sweep, so nothing of a refused sweep runs.
  engine::StatusOr<int64_t> LaunchSweep(const SweepPlan& plan);
  // Cancels every queued or running job of the sweep's runs; returns how many.
  engine::StatusOr<int> CancelSweep(int64_t sweep_id);
  engine::Status Command(int64_t job_id, const nlohmann::json& command);

  // Jobs that run elsewhere (server_app_remote.cc) report through these. Lines are numbered
  // from 0 over the job's life; a batch starting beyond what was taken is FailedPrecondition,
  // lines already taken are skipped, so a batch sent twice is stored once. Returns the count
  // taken. `exit`: the job's own end, with its last batch.
  engine::StatusOr<int64_t> IngestRemoteLines(int64_t job_id, int64_t first,
                                              const std::vector<std::string>& lines,
                                              const std::optional<RelayExit>& exit);
  // Appends a chunk to the job's upload `name` at `offset`, which must be its current size
  // (FailedPrecondition otherwise); returns the new size. *held: the size before.
  engine::StatusOr<int64_t> AppendUpload(int64_t job_id, const std::string& name, int64_t offset,
                                         const std::string& bytes, int64_t* held);
  // A file the server prepared for the job (a model to evaluate, a checkpoint to resume).
  engine::StatusOr<std::string> JobInputPath(int64_t job_id, const std::string& name);
  bool has_slurm() const { return slurm_ != nullptr; }
  // Waits until the job is finished or `seconds` pass. True when finished.
  bool WaitJob(int64_t job_id, double seconds);

  RunStore* store() { return store_.get(); }
  ScenarioStore* scenarios() { return scenarios_.get(); }
  SweepStore* sweeps() { return sweeps_.get(); }
  WsHub* hub() { return hub_.get(); }
  const ServerOptions& options() const { return options_; }
  std::string PrometheusText();
  double started_at_unix() const { return started_at_unix_; }

 private:
  void OnStarted(int64_t job_id, int64_t pid);
  // server_app_events.cc, with its steps. lines_after > 0: a remote job's line count once this
  // line is stored (kept in the same transaction as its event).
  void OnLine(int64_t job_id, const std::string& line, int64_t lines_after = 0);
  void OnFinished(int64_t job_id, job_protocol::JobStatus status, int exit_code,
                  const std::string& error);
  void PublishJobEvent(int64_t job_id, int64_t run_id, const std::string& type,
                       const nlohmann::json& data);
  engine::StatusOr<std::string> MaterialiseModel(const ModelRef& ref, const std::string& dir,
                                                 const std::string& name);
  // Hands the job to its executor: the local runner, or Slurm (SubmitToSlurm).
  engine::Status Submit(int64_t job_id, int64_t run_id, const nlohmann::json& spec,
                        const std::string& executor, const nlohmann::json& resources);
  engine::Status SubmitToSlurm(int64_t job_id, int64_t run_id, nlohmann::json spec,
                               const nlohmann::json& resources);
  engine::Status OpenSlurm();  // the executor config, and re-attaching to its jobs
  void OnSlurmPending(int64_t job_id, const std::string& reason);

  struct JobState {
    int64_t run_id = 0;
    std::string kind;
    int64_t total_frames = 0;    // train: frame budget; eval: episodes in the suite
    int64_t finished_units = 0;  // eval: episodes done
    std::string reported_error;  // the job's own "error" event: why it failed, in its words
    bool finished = false;
    bool remote = false;         // runs elsewhere (Slurm) and reports over HTTP
    int64_t lines_received = 0;  // remote: lines taken so far
    // Training progress is written at most every kProgressEvery_s (one UPDATE per episode
    // capped the server at ~10k episodes/s); the newest not yet written waits here, for the
    // next write or the job's end.
    double unwritten_progress = -1.0;
    std::string unwritten_summary;
    double progress_written_at_s = 0.0;
  };
  static constexpr double kProgressEvery_s = 0.1;
  void WriteUnwrittenProgress(int64_t job_id);
  void KeepArtefact(int64_t job_id, const JobState& state, JobEvent* event);
  engine::StatusOr<std::string> CheckedUpload(int64_t job_id, JobEvent* event);
  void RecordProgress(int64_t job_id, const JobState& state, const JobEvent& event);

  ServerOptions options_;
  std::unique_ptr<Db> db_;
  std::unique_ptr<RunStore> store_;
  std::unique_ptr<ScenarioStore> scenarios_;
  std::unique_ptr<SweepStore> sweeps_;
  std::unique_ptr<WsHub> hub_;
  std::unique_ptr<EventIngest> ingest_;
  std::unique_ptr<JobRunner> runner_;
  std::unique_ptr<SlurmExecutor> slurm_;  // only with --executor-config
  // One batch at a time per remote job (a resend may overlap the batch it repeats); jobs'
  // batches go in parallel, so the ingest stores them in shared transactions.
  std::mutex& RemoteLinesMutex(int64_t job_id);
  std::map<int64_t, std::unique_ptr<std::mutex>> remote_lines_mu_;  // guarded by mutex_
  std::unique_ptr<WsServer> ws_;
  std::unique_ptr<HttpServer> http_;
  std::mutex mutex_;
  std::condition_variable job_done_cv_;
  std::map<int64_t, JobState> jobs_;  // jobs of this server's lifetime
  double started_at_unix_ = 0.0;
};

// The route table of /api/v1 (one place; the OpenAPI document is checked against it).
std::vector<Route> ApiRoutes(ServerApp* app);

}  // namespace server
