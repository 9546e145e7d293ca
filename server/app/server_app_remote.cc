// ServerApp's side of jobs that run elsewhere: submitting to Slurm with a fresh token, the
// files a job downloads (inputs) and uploads (checkpoints, models), the numbered batches of
// lines it sends, and re-attaching to Slurm's jobs after a restart.
#include <cstdio>
#include <fstream>

#include <sys/stat.h>

#include "engine/blob.h"
#include "server/app/server_app.h"
#include "server/jobs/job_token.h"

namespace server {

using job_protocol::JobStatus;
using nlohmann::json;

namespace {

// The spec's fields that name a file the server wrote into the job's folder.
constexpr const char* kInputFields[][2] = {
    {"config", "iqn_model"}, {"config", "dqn_model"}, {"", "resume_checkpoint"}};

// A checkpoint holds the replay buffer: large, but bounded; a runaway job must not fill the disk.
constexpr int64_t kMaxUploadBytes = int64_t{32} << 30;

int64_t FileSize(const std::string& path) {
  struct stat st {};
  return stat(path.c_str(), &st) == 0 ? static_cast<int64_t>(st.st_size) : 0;
}

}  // namespace

engine::Status ServerApp::OpenSlurm() {
  engine::StatusOr<std::vector<uint8_t>> text = engine::ReadFileBytes(options_.executor_config);
  if (!text.ok())
    return engine::Status::InvalidArgument("--executor-config",
                                           "cannot read " + options_.executor_config);
  engine::StatusOr<SlurmConfig> config =
      ParseExecutorConfig(std::string(text->begin(), text->end()));
  if (!config.ok())
    return engine::Status::InvalidArgument(
        "--executor-config", options_.executor_config + ": " + config.status().ToString());
  if (config->artiqn_binary.empty()) config->artiqn_binary = options_.binary;
  SlurmExecutorOptions so;
  so.config = *config;
  so.heartbeat_timeout_s = options_.heartbeat_timeout_s;
  so.end_grace_s = options_.cancel_grace_s;
  SlurmCallbacks cb;
  cb.on_running = [this](int64_t job_id, const std::string& slurm_id) {
    int64_t run_id = 0;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      run_id = jobs_[job_id].run_id;
    }
    (void)store_->MarkJobRunning(job_id, 0);
    PublishJobEvent(job_id, run_id, "running", {{"status", "running"}, {"slurm_job_id", slurm_id}});
  };
  cb.on_pending = [this](int64_t job_id, const std::string& reason) {
    OnSlurmPending(job_id, reason);
  };
  cb.on_finished = [this](int64_t job_id, JobStatus status, int code, const std::string& error) {
    OnFinished(job_id, status, code, error);
  };
  slurm_ = std::make_unique<SlurmExecutor>(so, cb);

  // Re-attach: every Slurm job the store has as queued or running is watched again; its run
  // goes on where its lines left off.
  engine::StatusOr<std::vector<JobRecord>> active = store_->ActiveRemoteJobs("slurm");
  if (!active.ok()) return active.status();
  for (const JobRecord& job : *active) {
    engine::StatusOr<RunRecord> run = store_->GetRun(job.run_id);
    if (!run.ok()) continue;
    JobState state;
    state.run_id = job.run_id;
    state.kind = run->kind;
    state.remote = true;
    state.lines_received = job.lines_received;
    const json run_config = json::parse(run->config_json, nullptr, false);
    if (run->kind == "train" && run_config.is_object())
      state.total_frames = run_config.value("frames", int64_t{0});
    {
      std::lock_guard<std::mutex> lock(mutex_);
      jobs_[job.id] = state;
    }
    slurm_->Attach(job.id, job.external_id, job.status == "running");
    std::fprintf(stderr, "artiqn serve: re-attached to Slurm job %s (run %lld, job %lld)\n",
                 job.external_id.c_str(), static_cast<long long>(job.run_id),
                 static_cast<long long>(job.id));
  }
  return engine::Status::Ok();
}

void ServerApp::OnSlurmPending(int64_t job_id, const std::string& reason) {
  int64_t run_id = 0;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    run_id = jobs_[job_id].run_id;
  }
  PublishJobEvent(job_id, run_id, "queued", {{"status", "queued"}, {"slurm_reason", reason}});
}

engine::Status ServerApp::SubmitToSlurm(int64_t job_id, int64_t run_id, json spec,
                                        const json& resources) {
  // A job Slurm never took ends here, as any failed job does: stored, published, waited for.
  auto fail = [&](const engine::Status& why) {
    (void)store_->FinishJob(job_id, "failed", std::nullopt, why.message());
    PublishJobEvent(job_id, run_id, "failed",
                    {{"status", "failed"}, {"exit_code", -1}, {"error", why.message()}});
    {
      std::lock_guard<std::mutex> lock(mutex_);
      jobs_[job_id].finished = true;
    }
    job_done_cv_.notify_all();
    return why;
  };
  // What the server wrote into the job's folder travels as an input the job downloads; no
  // shared filesystem is assumed.
  const std::string dir = runner_->JobDir(job_id);
  json inputs = json::array();
  for (const auto& [object, key] : kInputFields) {
    json* holder = object[0] ? (spec.contains(object) ? &spec[object] : nullptr) : &spec;
    if (!holder || !holder->contains(key) || !(*holder)[key].is_string()) continue;
    const std::string path = (*holder)[key].get<std::string>();
    if (path.rfind(dir + "/", 0) != 0) continue;
    const std::string name = path.substr(dir.size() + 1);
    (*holder)[key] = "input:" + name;
    inputs.push_back(name);
  }
  spec["inputs"] = inputs;
  SlurmSubmission sub;
  sub.job_id = job_id;
  sub.run_id = run_id;
  sub.spec_json = spec.dump();
  sub.token = NewJobToken();
  sub.artiqn_binary = slurm_->config().artiqn_binary;
  if (!resources.is_null()) {
    engine::StatusOr<SlurmResources> r = ParseSlurmResources(resources.dump());
    if (!r.ok()) return fail(r.status());
    sub.resources = *r;
  }
  engine::Status marked = store_->SetJobExecutor(job_id, "slurm", Sha256Hex(sub.token));
  if (!marked.ok()) return fail(marked);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    jobs_[job_id].remote = true;
  }
  engine::StatusOr<std::string> slurm_id = slurm_->Submit(sub);
  if (!slurm_id.ok()) return fail(slurm_id.status());
  (void)store_->SetJobExternalId(job_id, *slurm_id);
  PublishJobEvent(job_id, run_id, "queued", {{"status", "queued"}, {"slurm_job_id", *slurm_id}});
  return engine::Status::Ok();
}

std::mutex& ServerApp::RemoteLinesMutex(int64_t job_id) {
  std::lock_guard<std::mutex> lock(mutex_);
  std::unique_ptr<std::mutex>& m = remote_lines_mu_[job_id];
  if (!m) m = std::make_unique<std::mutex>();
  return *m;
}

engine::StatusOr<int64_t> ServerApp::IngestRemoteLines(int64_t job_id, int64_t first,
                                                       const std::vector<std::string>& lines,
                                                       const std::optional<RelayExit>& exit) {
  std::lock_guard<std::mutex> one_batch(RemoteLinesMutex(job_id));
  int64_t received = 0;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = jobs_.find(job_id);
    if (it == jobs_.end() || !it->second.remote || it->second.finished)
      return engine::Status::FailedPrecondition("job " + std::to_string(job_id) +
                                                " is not an active remote job of this server");
    received = it->second.lines_received;
  }
  if (first > received)
    return engine::Status::FailedPrecondition("lines from " + std::to_string(received) +
                                              " are missing: send from line " +
                                              std::to_string(received));
  if (slurm_) slurm_->Heard(job_id);
  // Each line's event carries the count it brings the job to, stored in the event's
  // transaction: a server killed mid-batch counts exactly the lines it stored.
  for (size_t i = 0; i < lines.size(); ++i) {
    const int64_t line_no = first + static_cast<int64_t>(i);
    if (line_no >= received) OnLine(job_id, lines[i], line_no + 1);
  }
  const int64_t taken = std::max(received, first + static_cast<int64_t>(lines.size()));
  if (taken > received) {
    // Acknowledged only once in the database. A heartbeat line stores no event; the count
    // covers it too.
    ingest_->Flush();
    ENGINE_RETURN_IF_ERROR(store_->AdvanceLinesReceived(job_id, taken));
    std::lock_guard<std::mutex> lock(mutex_);
    jobs_[job_id].lines_received = taken;
  }
  if (exit && slurm_) slurm_->RelayEnded(job_id, *exit);
  return taken;
}

engine::StatusOr<int64_t> ServerApp::AppendUpload(int64_t job_id, const std::string& name,
                                                  int64_t offset, const std::string& bytes,
                                                  int64_t* held) {
  const std::string dir = runner_->JobDir(job_id) + "/uploads";
  if (mkdir(runner_->JobDir(job_id).c_str(), 0755) != 0 && errno != EEXIST)
    return engine::Status::IoError("cannot create the job's folder");
  if (mkdir(dir.c_str(), 0755) != 0 && errno != EEXIST)
    return engine::Status::IoError("cannot create the job's upload folder");
  const std::string path = dir + "/" + name;
  const int64_t size = FileSize(path);
  *held = size;
  if (size + static_cast<int64_t>(bytes.size()) > kMaxUploadBytes)
    return engine::Status::InvalidArgument(
        "body", "upload " + name + " would pass " + std::to_string(kMaxUploadBytes >> 30) +
                    " GiB, the most a job may upload as one file");
  if (offset != size)
    return engine::Status::FailedPrecondition("upload " + name + " holds " + std::to_string(size) +
                                              " bytes; send from there");
  std::ofstream out(path, std::ios::binary | std::ios::app);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) return engine::Status::IoError("cannot write upload " + name);
  return size + static_cast<int64_t>(bytes.size());
}

engine::StatusOr<std::string> ServerApp::JobInputPath(int64_t job_id, const std::string& name) {
  const std::string path = runner_->JobDir(job_id) + "/" + name;
  struct stat st {};
  if (name.find('/') != std::string::npos || stat(path.c_str(), &st) != 0 || !S_ISREG(st.st_mode))
    return engine::Status::NotFound("job " + std::to_string(job_id) + " has no input " + name);
  return path;
}

}  // namespace server
