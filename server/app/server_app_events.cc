// ServerApp's side of the job protocol: each line a job writes is read once (ParseJobEvent), its
// files are taken into the store, the run's progress follows it, and the ingest stores and
// streams it.
#include <algorithm>
#include <chrono>
#include <cstdio>

#include "engine/blob.h"
#include "server/app/server_app.h"
#include "server/jobs/job_token.h"

namespace server {

using job_protocol::EventType;
using nlohmann::json;

namespace {
// The number at `key`, or `fallback` when it is missing or not a number: progress is
// best-effort and a job's odd field must not stop its events.
double SteadySeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

double NumberOr(const json& e, const char* key, double fallback) {
  const auto it = e.find(key);
  return it != e.end() && it->is_number() ? it->get<double>() : fallback;
}
}  // namespace

void ServerApp::OnLine(int64_t job_id, const std::string& line, int64_t lines_after) {
  engine::StatusOr<JobEvent> parsed = ParseJobEvent(line);
  if (parsed.ok() && parsed->type == EventType::kHeartbeat) return;  // the runner saw it
  JobState state;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    state = jobs_[job_id];
  }
  if (!parsed.ok()) {
    // Kept in the run's events as a warning, so a protocol slip shows where the run is read.
    const std::string why = "job " + std::to_string(job_id) +
                            " wrote an event the server refused (" + parsed.status().ToString() +
                            "): " + line.substr(0, 200);
    std::fprintf(stderr, "artiqn serve: %s\n", why.c_str());
    const char* type = job_protocol::EventTypeName(EventType::kWarning);
    ingest_->Push(state.run_id, type, json{{"type", type}, {"message", why}}.dump(), {},
                  lines_after > 0 ? job_id : 0, lines_after);
    return;
  }
  JobEvent& event = *parsed;
  if (event.type == EventType::kCheckpoint || event.type == EventType::kModel) {
    KeepArtefact(job_id, state, &event);
  }
  if (event.type == EventType::kError && event.data.value("message", json()).is_string()) {
    std::lock_guard<std::mutex> lock(mutex_);
    jobs_[job_id].reported_error = event.data["message"].get<std::string>();
  }
  RecordProgress(job_id, state, event);
  ingest_->Push(state.run_id, event.type_name, event.data.dump(), std::move(event.row),
                lines_after > 0 ? job_id : 0, lines_after);
}

// A checkpoint or model file the job wrote into its own folder (or, for a remote job, uploaded
// into the server's folder for it) goes into the store; the event keeps no path (it means
// nothing outside the job's folder).
void ServerApp::KeepArtefact(int64_t job_id, const JobState& state, JobEvent* event) {
  std::string path;
  if (state.remote) {
    engine::StatusOr<std::string> upload = CheckedUpload(job_id, event);
    if (!upload.ok()) {
      const char* type = job_protocol::EventTypeName(EventType::kWarning);
      const std::string why =
          std::string(event->type_name) + " not kept: " + upload.status().message();
      ingest_->Push(state.run_id, type, json{{"type", type}, {"message", why}}.dump());
      return;
    }
    path = *upload;
  } else {
    const json path_field = event->data.value("path", json());
    event->data.erase("path");
    if (!path_field.is_string()) return;
    path = path_field.get<std::string>();
    const std::string dir = runner_->JobDir(job_id);
    if (path.rfind(dir + "/", 0) != 0 || path.find("..") != std::string::npos) return;
  }
  engine::StatusOr<std::vector<uint8_t>> bytes = engine::ReadFileBytes(path);
  if (!bytes.ok()) return;
  const int64_t run_id = state.run_id;
  if (event->type == EventType::kCheckpoint) {
    const auto frames = static_cast<int64_t>(NumberOr(event->data, "frames", 0.0));
    const engine::Status stored =
        store_->PutCheckpoint(run_id, frames, json{{"frames", frames}}.dump(), *bytes);
    // Once in the database the file is redundant; the job only ever writes new ones.
    if (stored.ok()) std::remove(path.c_str());
  } else {
    const std::string header = event->data.contains("header") ? event->data["header"].dump() : "{}";
    if (store_->PutModel(run_id, header, *bytes).ok() && state.remote) std::remove(path.c_str());
  }
}

// A remote job's artefact event names its upload with the size and SHA-256 it sent; the file
// is kept only when both match what arrived.
engine::StatusOr<std::string> ServerApp::CheckedUpload(int64_t job_id, JobEvent* event) {
  const json name = event->data.value("upload", json());
  const json sha = event->data.value("sha256", json());
  const json size = event->data.value("size", json());
  for (const char* key : {"upload", "sha256", "size"}) event->data.erase(key);
  event->data.erase("path");
  if (!name.is_string() || !sha.is_string() || !size.is_number_integer())
    return engine::Status::InvalidArgument("data.upload",
                                           "a remote job names its upload, sha256 and size");
  const std::string n = name.get<std::string>();
  if (n.empty() || n.find('/') != std::string::npos || n.find("..") != std::string::npos)
    return engine::Status::InvalidArgument("data.upload", "must be a plain file name");
  const std::string path = runner_->JobDir(job_id) + "/uploads/" + n;
  engine::StatusOr<std::vector<uint8_t>> bytes = engine::ReadFileBytes(path);
  if (!bytes.ok()) return engine::Status::NotFound("upload " + n + " never arrived");
  if (static_cast<int64_t>(bytes->size()) != size.get<int64_t>())
    return engine::Status::Corrupt("upload " + n + " holds " + std::to_string(bytes->size()) +
                                   " bytes, the job sent " + std::to_string(size.get<int64_t>()));
  if (!SameDigest(Sha256Hex(bytes->data(), bytes->size()), sha.get<std::string>()))
    return engine::Status::Corrupt("upload " + n + ": its SHA-256 differs from the job's");
  return path;
}

// The run's progress in [0, 1] and its summary (the latest figures the runs list shows).
void ServerApp::RecordProgress(int64_t job_id, const JobState& state, const JobEvent& event) {
  const json& e = event.data;
  const int64_t run_id = state.run_id;
  if (event.type == EventType::kDone && state.kind == "flight" &&
      e.value("outcome", json()).is_string()) {
    (void)store_->SetRunOutcome(run_id, e["outcome"].get<std::string>());
    (void)store_->SetRunProgress(run_id, 1.0, e.dump());
  }
  if (state.total_frames <= 0) return;
  const auto step = static_cast<int64_t>(NumberOr(e, "step", 0.0));
  if (event.type == EventType::kFrame && step % 10 == 0) {
    // A flight's progress is its step budget; its summary the latest state (not the quantiles).
    json summary = {{"step", step}};
    for (const char* key : {"t", "x", "y", "alpha", "rtv"})
      if (e.contains(key)) summary[key] = e[key];
    const double progress = std::min(1.0, static_cast<double>(step) / state.total_frames);
    (void)store_->SetRunProgress(run_id, progress, summary.dump());
  } else if (event.type == EventType::kEpisode) {
    const double progress = std::min(1.0, NumberOr(e, "frames", 0.0) / state.total_frames);
    const double now_s = SteadySeconds();
    {
      std::lock_guard<std::mutex> lock(mutex_);
      JobState& s = jobs_[job_id];
      s.unwritten_progress = progress;
      s.unwritten_summary = e.dump();
      if (now_s - s.progress_written_at_s < kProgressEvery_s) return;
      s.progress_written_at_s = now_s;
    }
    WriteUnwrittenProgress(job_id);
  } else if (event.type == EventType::kEvalEpisode) {
    std::lock_guard<std::mutex> lock(mutex_);
    JobState& s = jobs_[job_id];
    const int64_t done = ++s.finished_units;
    if (done % 10 == 0 || done == s.total_frames) {
      (void)store_->SetRunProgress(
          run_id, std::min(1.0, static_cast<double>(done) / s.total_frames), e.dump());
    }
  }
}

void ServerApp::WriteUnwrittenProgress(int64_t job_id) {
  int64_t run_id = 0;
  double progress = -1.0;
  std::string summary;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    JobState& s = jobs_[job_id];
    run_id = s.run_id;
    progress = s.unwritten_progress;
    summary.swap(s.unwritten_summary);
    s.unwritten_progress = -1.0;
  }
  if (progress >= 0.0) (void)store_->SetRunProgress(run_id, progress, summary);
}

}  // namespace server
