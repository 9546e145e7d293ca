#include "server/app/server_app.h"

#include <chrono>
#include <cstdio>
#include <sstream>

#include <sys/stat.h>

#include "engine/blob.h"
#include "engine/rl/model.h"
#include "server/jobs/job_protocol.h"
#include "server/store/migrate.h"

namespace server {
namespace {

using job_protocol::JobStatus;
using nlohmann::json;

double UnixNow() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

engine::Status MakeDirs(const std::string& path) {
  std::string partial;
  std::stringstream ss(path);
  std::string part;
  if (!path.empty() && path[0] == '/') partial = "/";
  while (std::getline(ss, part, '/')) {
    if (part.empty()) continue;
    partial += part + "/";
    if (mkdir(partial.c_str(), 0755) != 0 && errno != EEXIST)
      return engine::Status::IoError("cannot create directory " + partial);
  }
  return engine::Status::Ok();
}

bool IsTerminal(const std::string& status) { return job_protocol::IsTerminalStatusName(status); }

}  // namespace

ServerApp::ServerApp(ServerOptions options) : options_(std::move(options)) {}

ServerApp::~ServerApp() { Stop(); }

int ServerApp::http_port() const { return http_ ? http_->port() : 0; }
int ServerApp::ws_port() const { return ws_ ? ws_->port() : 0; }

engine::Status ServerApp::Open() {
  started_at_unix_ = UnixNow();
  ENGINE_RETURN_IF_ERROR(options_.Finalize());
  ENGINE_RETURN_IF_ERROR(MakeDirs(options_.data_dir + "/jobs"));
  engine::StatusOr<std::unique_ptr<Db>> db = Db::Open(options_.db_path);
  if (!db.ok()) return db.status();
  db_ = std::move(db.value());
  engine::StatusOr<std::vector<Migration>> migrations = LoadMigrations(options_.migrations_dir);
  if (!migrations.ok()) return migrations.status();
  engine::StatusOr<int> version = Migrate(db_.get(), *migrations);
  if (!version.ok()) return version.status();
  store_ = std::make_unique<RunStore>(db_.get());
  scenarios_ = std::make_unique<ScenarioStore>(db_.get());
  sweeps_ = std::make_unique<SweepStore>(db_.get());
  // Slurm jobs go on while the server is down: with the executor configured they are
  // re-attached below (OpenSlurm), not interrupted.
  const bool with_slurm = !options_.executor_config.empty();
  engine::StatusOr<std::vector<int64_t>> interrupted = store_->MarkInterrupted(
      "the server stopped while this run was queued or running", with_slurm ? "slurm" : "");
  if (!interrupted.ok()) return interrupted.status();
  for (int64_t run_id : *interrupted)
    std::fprintf(stderr,
                 "artiqn serve: run %lld was interrupted by a server stop; "
                 "POST /api/v1/runs/%lld/resume continues it\n",
                 static_cast<long long>(run_id), static_cast<long long>(run_id));

  RunStore* store = store_.get();
  hub_ = std::make_unique<WsHub>(WsHubOptions{}, [store](const std::string& topic, int64_t since) {
    // Page through the store: a client far behind gets everything, not the first page.
    constexpr int kPage = 10000;
    std::vector<WsMessage> out;
    for (int64_t after = since;;) {
      engine::StatusOr<std::vector<StoredEvent>> events =
          topic == "jobs" ? store->JobEventsSince(after, kPage)
                          : store->EventsSince(std::stoll(topic.substr(4)), after, kPage);
      if (!events.ok() || events->empty()) break;
      for (const StoredEvent& e : *events) out.push_back({topic, e.seq, e.type, e.data_json});
      after = events->back().seq;
      if (static_cast<int>(events->size()) < kPage) break;
    }
    return out;
  });
  ingest_ = std::make_unique<EventIngest>(store_.get(), hub_.get());

  JobRunnerOptions ro;
  ro.binary = options_.binary;
  ro.work_dir = options_.data_dir + "/jobs";
  ro.max_jobs = options_.max_jobs;
  ro.heartbeat_timeout_s = options_.heartbeat_timeout_s;
  ro.cancel_grace_s = options_.cancel_grace_s;
  JobCallbacks cb;
  cb.on_started = [this](int64_t job, int64_t pid) { OnStarted(job, pid); };
  cb.on_line = [this](int64_t job, const std::string& line) { OnLine(job, line); };
  cb.on_finished = [this](int64_t job, JobStatus status, int code, const std::string& err) {
    OnFinished(job, status, code, err);
  };
  runner_ = std::make_unique<JobRunner>(ro, cb);
  if (with_slurm) ENGINE_RETURN_IF_ERROR(OpenSlurm());
  return engine::Status::Ok();
}

engine::Status ServerApp::Start() {
  ENGINE_RETURN_IF_ERROR(Open());
  HttpServerOptions ho;
  ho.host = options_.host;
  ho.port = options_.port;
  ho.web_dir = options_.web_dir;
  ho.token = options_.token;
  ho.request_head_timeout_s = options_.request_head_timeout_s;
  ho.keep_alive_timeout_s = options_.keep_alive_timeout_s;
  http_ = std::make_unique<HttpServer>(ho, ApiRoutes(this));
  ENGINE_RETURN_IF_ERROR(http_->Start());

  WsServerOptions wo;
  wo.host = options_.host;
  wo.port = options_.ws_port;
  wo.token = options_.token;
  wo.allowed_origins = options_.allowed_origins;
  if (wo.allowed_origins.empty()) {
    const std::string port = std::to_string(http_->port());
    wo.allowed_origins = {"http://" + options_.host + ":" + port, "http://localhost:" + port,
                          "http://127.0.0.1:" + port};
  }
  ws_ = std::make_unique<WsServer>(wo, hub_.get());
  ENGINE_RETURN_IF_ERROR(ws_->Start());
  return engine::Status::Ok();
}

void ServerApp::Stop() {
  if (http_) http_->Stop();
  if (runner_) runner_->Shutdown();
  if (slurm_) slurm_->Shutdown();  // the Slurm jobs go on; the next start re-attaches
  if (ingest_) ingest_->Stop();
  if (ws_) ws_->Stop();
}

void ServerApp::PublishJobEvent(int64_t job_id, int64_t run_id, const std::string& type,
                                const json& data) {
  json d = data;
  d["job_id"] = job_id;
  d["run_id"] = run_id;
  engine::StatusOr<int64_t> seq = store_->AppendJobEvent(job_id, run_id, type, d.dump());
  if (seq.ok()) hub_->Publish(WsMessage{"jobs", *seq, type, d.dump()});
}

engine::StatusOr<std::string> ServerApp::MaterialiseModel(const ModelRef& ref,
                                                          const std::string& dir,
                                                          const std::string& name) {
  if (ref.empty()) return std::string();
  std::vector<uint8_t> bytes;
  if (ref.run_id > 0) {
    engine::StatusOr<std::vector<uint8_t>> blob = store_->GetModel(ref.run_id);
    if (!blob.ok())
      return engine::Status::InvalidArgument(
          "config." + name, "run " + std::to_string(ref.run_id) + " has no trained model");
    bytes = std::move(blob.value());
  } else {
    const std::string path = options_.models_dir + "/" + ref.file.substr(7);
    engine::StatusOr<std::vector<uint8_t>> file = engine::ReadFileBytes(path);
    if (!file.ok())
      return engine::Status::InvalidArgument("config." + name, ref.file + " does not exist");
    bytes = std::move(file.value());
  }
  const std::string path = dir + "/" + name + ".model";
  ENGINE_RETURN_IF_ERROR(engine::WriteFileAtomic(path, bytes));
  return path;
}

engine::Status ServerApp::Submit(int64_t job_id, int64_t run_id, const json& spec,
                                 const std::string& executor, const json& resources) {
  if (executor == "slurm") return SubmitToSlurm(job_id, run_id, spec, resources);
  runner_->Submit(JobLaunch{job_id, run_id, spec.dump()});
  PublishJobEvent(job_id, run_id, "queued", {{"status", "queued"}});
  return engine::Status::Ok();
}

engine::StatusOr<std::pair<int64_t, int64_t>> ServerApp::Launch(const JobRequest& request) {
  const std::string name = request.name.empty() ? request.kind : request.name;
  if (request.executor == "slurm" && !slurm_)
    return engine::Status::InvalidArgument(
        "executor", "this server has no Slurm executor (start it with --executor-config FILE)");
  // Models are resolved and read before anything is stored: a bad reference, a file that is not
  // a model or a model of the wrong kind leaves no run behind, and the answer names the field
  // (never a path on the server).
  if (request.kind == "eval" || request.kind == "flight") {
    const bool art_flight = request.kind == "flight" && request.config.value("art", true);
    for (const auto& [ref, field] : {std::pair{&request.iqn, "iqn"}, std::pair{&request.dqn, "dqn"},
                                     std::pair{&request.model, "model"}}) {
      if (ref->empty()) continue;
      const std::string slot = field;
      const std::string key = "config." + slot;
      engine::StatusOr<std::vector<uint8_t>> bytes =
          ref->run_id > 0 ? store_->GetModel(ref->run_id)
                          : engine::ReadFileBytes(options_.models_dir + "/" + ref->file.substr(7));
      if (!bytes.ok()) {
        return engine::Status::InvalidArgument(
            key, ref->run_id > 0 ? "run " + std::to_string(ref->run_id) + " has no trained model"
                                 : ref->file + " does not exist");
      }
      engine::StatusOr<engine::ModelInfo> info = engine::ReadModelInfo(*bytes);
      const std::string named = ref->run_id > 0 ? "run " + std::to_string(ref->run_id) : ref->file;
      if (!info.ok())
        return engine::Status::InvalidArgument(
            key, named + " is not a model file (" + info.status().message() + ")");
      const bool is_dqn = info->algo == engine::Algo::kDqn;
      if (slot == "iqn" && is_dqn)
        return engine::Status::InvalidArgument(key, named + " is a DQN model; this slot takes IQN");
      if (slot == "dqn" && !is_dqn)
        return engine::Status::InvalidArgument(key,
                                               named + " is an IQN model; this slot takes DQN");
      if (slot == "model" && is_dqn && art_flight)
        return engine::Status::InvalidArgument(
            key, named +
                     " is a DQN model: it has no return distribution, so ART (RTV) cannot fly "
                     "it; choose an IQN model or set art to false");
    }
  }
  engine::StatusOr<std::pair<int64_t, int64_t>> ids =
      store_->CreateRun(request.kind, name, request.config.dump(), std::nullopt);
  if (!ids.ok()) return ids.status();
  const auto [run_id, job_id] = *ids;
  const std::string dir = runner_->JobDir(job_id);
  ENGINE_RETURN_IF_ERROR(MakeDirs(dir));
  json spec = {{"job_id", job_id},
               {"run_id", run_id},
               {"kind", request.kind},
               {"out_dir", dir},
               {"heartbeat_s", 1.0}};
  JobState state;
  state.run_id = run_id;
  state.kind = request.kind;
  if (request.kind == "train") {
    spec["config"] = request.config;
    state.total_frames = request.config.value("frames", int64_t{0});
  } else if (request.kind == "flight") {
    engine::StatusOr<std::string> model = MaterialiseModel(request.model, dir, "model");
    if (!model.ok()) {
      (void)store_->FinishJob(job_id, "failed", std::nullopt, model.status().message());
      return model.status();
    }
    spec["config"] = FlightWorkerConfig(request, *model);
    state.total_frames = request.config.value("max_steps", int64_t{600});
  } else {
    engine::StatusOr<std::string> iqn = MaterialiseModel(request.iqn, dir, "iqn");
    engine::StatusOr<std::string> dqn = MaterialiseModel(request.dqn, dir, "dqn");
    if (!iqn.ok() || !dqn.ok()) {
      const engine::Status s = !iqn.ok() ? iqn.status() : dqn.status();
      (void)store_->FinishJob(job_id, "failed", std::nullopt, s.message());
      return s;
    }
    spec["config"] = EvalWorkerConfig(request, *iqn, *dqn);
    const int agents = (request.iqn.empty() ? 0 : 6) + (request.dqn.empty() ? 0 : 1);
    state.total_frames = static_cast<int64_t>(agents) *
                         static_cast<int64_t>(request.config["n_obs"].size()) *
                         request.config["episodes"].get<int64_t>();
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    jobs_[job_id] = state;
  }
  ENGINE_RETURN_IF_ERROR(Submit(job_id, run_id, spec, request.executor, request.resources));
  return std::pair<int64_t, int64_t>{job_id, run_id};
}

engine::StatusOr<int64_t> ServerApp::Resume(int64_t run_id) {
  engine::StatusOr<RunRecord> run = store_->GetRun(run_id);
  if (!run.ok()) return run.status();
  if (run->kind != "train")
    return engine::Status::FailedPrecondition("only training runs can be resumed");
  if (run->status != "interrupted" && run->status != "cancelled" && run->status != "failed")
    return engine::Status::FailedPrecondition("run " + std::to_string(run_id) + " is " +
                                              run->status +
                                              "; only interrupted, cancelled or "
                                              "failed runs can be resumed");
  int64_t frames = 0;
  engine::StatusOr<std::vector<uint8_t>> ckpt = store_->LatestCheckpoint(run_id, &frames);
  if (!ckpt.ok())
    return engine::Status::FailedPrecondition("run " + std::to_string(run_id) +
                                              " has no checkpoint to resume from");
  engine::StatusOr<JobRecord> last = store_->LatestJob(run_id);
  const std::string executor = last.ok() ? last->executor : "local";
  if (executor == "slurm" && !slurm_)
    return engine::Status::FailedPrecondition(
        "run " + std::to_string(run_id) +
        " ran on Slurm, and this server has no Slurm executor (--executor-config FILE)");
  engine::StatusOr<int64_t> job = store_->CreateJob(run_id, /*resume=*/true);
  if (!job.ok()) return job.status();
  const std::string dir = runner_->JobDir(*job);
  ENGINE_RETURN_IF_ERROR(MakeDirs(dir));
  const std::string ckpt_path = dir + "/resume.ckpt";
  ENGINE_RETURN_IF_ERROR(engine::WriteFileAtomic(ckpt_path, *ckpt));
  const json config = json::parse(run->config_json, nullptr, false);
  JobState state;
  state.run_id = run_id;
  state.kind = "train";
  state.total_frames = config.is_object() ? config.value("frames", int64_t{0}) : 0;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    jobs_[*job] = state;
  }
  json spec = {{"job_id", *job},
               {"run_id", run_id},
               {"kind", "train"},
               {"config", config},
               {"resume_checkpoint", ckpt_path},
               {"out_dir", dir},
               {"heartbeat_s", 1.0}};
  ENGINE_RETURN_IF_ERROR(Submit(*job, run_id, spec, executor, json()));
  return *job;
}

engine::Status ServerApp::Cancel(int64_t job_id) {
  engine::StatusOr<JobRecord> job = store_->GetJob(job_id);
  if (!job.ok()) return job.status();
  if (IsTerminal(job->status))
    return engine::Status::FailedPrecondition("job " + std::to_string(job_id) + " already " +
                                              job->status);
  const bool cancelled =
      job->executor == "slurm" ? slurm_ && slurm_->Cancel(job_id) : runner_->Cancel(job_id);
  if (!cancelled)
    return engine::Status::FailedPrecondition("job " + std::to_string(job_id) + " is not active");
  return engine::Status::Ok();
}

engine::Status ServerApp::Command(int64_t job_id, const json& command) {
  engine::StatusOr<JobRecord> job = store_->GetJob(job_id);
  if (!job.ok()) return job.status();
  engine::StatusOr<RunRecord> run = store_->GetRun(job->run_id);
  if (!run.ok()) return run.status();
  if (run->kind != "flight")
    return engine::Status::FailedPrecondition("commands are for flight jobs; job " +
                                              std::to_string(job_id) + " is a " + run->kind +
                                              " job");
  if (!runner_->SendCommand(job_id, command.dump()))
    return engine::Status::FailedPrecondition("job " + std::to_string(job_id) + " is not running");
  return engine::Status::Ok();
}

bool ServerApp::WaitJob(int64_t job_id, double seconds) {
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::microseconds(static_cast<int64_t>(seconds * 1e6));
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    auto it = jobs_.find(job_id);
    if (it != jobs_.end() && it->second.finished) return true;
    if (it == jobs_.end()) {  // a job of an earlier server lifetime: ask the store
      lock.unlock();
      engine::StatusOr<JobRecord> job = store_->GetJob(job_id);
      lock.lock();
      return job.ok() && IsTerminal(job->status);
    }
    if (job_done_cv_.wait_until(lock, deadline) == std::cv_status::timeout) {
      it = jobs_.find(job_id);
      return it != jobs_.end() && it->second.finished;
    }
  }
}

void ServerApp::OnStarted(int64_t job_id, int64_t pid) {
  int64_t run_id = 0;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    run_id = jobs_[job_id].run_id;
  }
  (void)store_->MarkJobRunning(job_id, pid);
  PublishJobEvent(job_id, run_id, "running", {{"status", "running"}, {"pid", pid}});
}

void ServerApp::OnFinished(int64_t job_id, JobStatus status, int exit_code,
                           const std::string& runner_error) {
  ingest_->Flush();  // every event of the job is stored before its end is
  int64_t run_id = 0;
  std::string error = runner_error;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    run_id = jobs_[job_id].run_id;
    // A job that exited with a code after saying why it failed is best explained by its own
    // words; the runner's account (signals, lost heartbeats) is kept otherwise.
    const std::string& reported = jobs_[job_id].reported_error;
    if (status == JobStatus::kFailed && !reported.empty() &&
        runner_error.rfind("exit code ", 0) == 0)
      error = reported;
  }
  WriteUnwrittenProgress(job_id);  // the last episode's summary, whatever the end
  if (status == JobStatus::kSucceeded) {
    engine::StatusOr<RunRecord> run = store_->GetRun(run_id);
    if (run.ok()) (void)store_->SetRunProgress(run_id, 1.0, run->summary_json);
  }
  const std::string name = JobStatusName(status);
  (void)store_->FinishJob(job_id, name, exit_code, error);
  PublishJobEvent(job_id, run_id, name,
                  {{"status", name}, {"exit_code", exit_code}, {"error", error}});
  {
    std::lock_guard<std::mutex> lock(mutex_);
    jobs_[job_id].finished = true;
  }
  job_done_cv_.notify_all();
}

std::string ServerApp::PrometheusText() {
  std::ostringstream out;
  const double uptime = std::max(1e-3, UnixNow() - started_at_unix_);
  out << "# HELP artiqn_jobs Jobs of this server by state.\n# TYPE artiqn_jobs gauge\n";
  int finished = 0;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& [id, s] : jobs_) finished += s.finished ? 1 : 0;
  }
  const int slurm_running = slurm_ ? slurm_->running_count() : 0;
  const int slurm_queued = slurm_ ? slurm_->queued_count() : 0;
  out << "artiqn_jobs{state=\"running\"} " << runner_->running_count() + slurm_running << "\n";
  out << "artiqn_jobs{state=\"queued\"} " << runner_->queued_count() + slurm_queued << "\n";
  out << "artiqn_jobs{state=\"finished\"} " << finished << "\n";
  out << "# HELP artiqn_events_stored_total Job events stored.\n# TYPE artiqn_events_stored_total "
         "counter\n";
  out << "artiqn_events_stored_total " << ingest_->stored_events() << "\n";
  out << "# HELP artiqn_events_per_second Events stored per second since start.\n"
         "# TYPE artiqn_events_per_second gauge\n";
  out << "artiqn_events_per_second " << ingest_->stored_events() / uptime << "\n";
  out << "# HELP artiqn_ws_clients Connected WebSocket clients.\n# TYPE artiqn_ws_clients gauge\n";
  out << "artiqn_ws_clients " << hub_->client_count() << "\n";
  out << "# HELP artiqn_ws_dropped_total Frames dropped for slow clients.\n"
         "# TYPE artiqn_ws_dropped_total counter\n";
  out << "artiqn_ws_dropped_total " << hub_->dropped_messages() << "\n";
  const HttpStats& s = http_->stats();
  out << "# HELP artiqn_http_requests_total HTTP requests served.\n"
         "# TYPE artiqn_http_requests_total counter\n";
  out << "artiqn_http_requests_total " << s.requests.load() << "\n";
  out << "# HELP artiqn_http_request_duration_seconds Request latency.\n"
         "# TYPE artiqn_http_request_duration_seconds histogram\n";
  static const char* kLe[HttpStats::kBuckets] = {"0.001", "0.005", "0.01", "0.05",
                                                 "0.1",   "0.5",   "1",    "+Inf"};
  int64_t cumulative = 0;
  for (int i = 0; i < HttpStats::kBuckets; ++i) {
    cumulative += s.latency_buckets[i].load();
    out << "artiqn_http_request_duration_seconds_bucket{le=\"" << kLe[i] << "\"} " << cumulative
        << "\n";
  }
  out << "artiqn_http_request_duration_seconds_sum " << s.latency_sum_us.load() / 1e6 << "\n";
  out << "artiqn_http_request_duration_seconds_count " << cumulative << "\n";
  out << "# HELP artiqn_http_connections_closed_total Connections the server closed, by reason.\n"
         "# TYPE artiqn_http_connections_closed_total counter\n";
  out << "artiqn_http_connections_closed_total{reason=\"request_head_timeout\"} "
      << s.closed_request_head_timeout.load() << "\n";
  return out.str();
}

}  // namespace server
