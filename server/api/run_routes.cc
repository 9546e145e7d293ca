// The /runs and /tags routes: the stored runs, their annotations, curves, episodes, trajectories,
// reports, exports and models.
#include <algorithm>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <tuple>

#include <nlohmann/json.hpp>

#include "engine/rl/eval_spec.h"
#include "server/api/report.h"
#include "server/api/route_helpers.h"
#include "server/app/server_app.h"
#include "server/jobs/job_protocol.h"
#include "server/jobs/job_token.h"

namespace server {
namespace {

using engine::Status;
using nlohmann::json;

// Recent GET /runs answers keyed by their query, valid while the store's version is unchanged:
// dashboards and CI poll the same listing far more often than runs change.
class RunsListCache {
 public:
  using Body = std::shared_ptr<const std::string>;
  // Only a pointer is copied under the lock: with dozens of workers on few cores a thread
  // preempted while holding a longer lock stalls every other reader.
  Body Get(const std::string& key, uint64_t version) {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = entries_.find(key);
    if (it == entries_.end() || it->second.first != version) return nullptr;
    return it->second.second;
  }
  void Put(const std::string& key, uint64_t version, Body body) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (entries_.size() >= 64) entries_.clear();  // a handful of distinct queries is the norm
    entries_[key] = {version, std::move(body)};
  }

 private:
  std::mutex mutex_;
  std::map<std::string, std::pair<uint64_t, Body>> entries_;
};

// The filters and page of GET /api/v1/runs; false after writing the 400 that names the field.
bool ReadRunQuery(const HttpRequest& req, RunQuery* q, HttpResponse* res) {
  q->kind = req.Query("kind");
  q->status = req.Query("status");
  q->name = req.Query("name");
  q->tag = req.Query("tag");
  q->model = req.Query("model");
  const auto& kinds = job_protocol::kJobKinds;
  job_protocol::JobStatus status;
  if (!q->kind.empty() &&
      std::find(std::begin(kinds), std::end(kinds), q->kind) == std::end(kinds)) {
    return RefuseField(res, "kind", "kind must be train, eval or flight");
  }
  if (!q->status.empty() && !job_protocol::ParseJobStatus(q->status, &status)) {
    return RefuseField(res, "status", "unknown status");
  }
  for (const auto& [field, value, max_chars] :
       {std::tuple{"name", &q->name, size_t{200}},
        std::tuple{"tag", &q->tag, static_cast<size_t>(kMaxTagChars)},
        std::tuple{"model", &q->model, size_t{200}}}) {
    if (value->size() > max_chars) {
      return RefuseField(res, field, std::string(field) + " is too long");
    }
  }
  if (req.HasQuery("seed")) {
    int64_t seed;
    if (!QueryInt(req, "seed", 0, static_cast<int64_t>(engine::kMaxJsonSeed), 0, &seed, res)) {
      return false;
    }
    q->seed = seed;
  }
  int64_t limit, offset;
  if (!QueryInt(req, "limit", 1, 500, 50, &limit, res)) return false;
  if (!QueryInt(req, "offset", 0, 1000000000, 0, &offset, res)) return false;
  q->limit = static_cast<int>(limit);
  q->offset = static_cast<int>(offset);
  return true;
}

// GET /api/v1/runs: the page as JSON text, cached until the store changes.
void ListRunsRoute(RunStore* store, RunsListCache* runs_cache, const HttpRequest& req,
                   HttpResponse* res) {
  RunQuery q;
  if (!ReadRunQuery(req, &q, res)) return;
  // Read the version before the listing: a change committed meanwhile bumps it past this
  // entry, so a cached answer is never older than the version it is served for.
  const uint64_t version = store->version();
  const std::string key = q.kind + '\n' + q.status + '\n' + q.name + '\n' + q.tag + '\n' + q.model +
                          '\n' + (q.seed ? std::to_string(*q.seed) : "-") + '\n' +
                          std::to_string(q.limit) + '\n' + std::to_string(q.offset);
  if (RunsListCache::Body cached = runs_cache->Get(key, version)) {
    return WriteJson(res, 200, *cached);
  }
  auto runs = store->ListRuns(q);
  if (!runs.ok()) return WriteStatus(res, runs.status());
  std::string body = "{\"runs\":[";
  for (size_t i = 0; i < runs->first.size(); ++i) {
    if (i > 0) body += ',';
    body += RunListItemJson(runs->first[i]);
  }
  body += "],\"total\":" + std::to_string(runs->second) + ",\"limit\":" + std::to_string(q.limit) +
          ",\"offset\":" + std::to_string(q.offset) + "}";
  runs_cache->Put(key, version, std::make_shared<const std::string>(body));
  WriteJson(res, 200, body);
}

// GET /api/v1/runs/{id}
void GetRunRoute(RunStore* store, const HttpRequest& req, HttpResponse* res) {
  int64_t id;
  if (!ParseId(req.path_params[0], "id", &id, res)) return;
  auto run = store->GetRun(id);
  if (!run.ok()) return WriteStatus(res, run.status());
  json j = RunJson(*run);
  auto keys = store->MetricKeys(id);
  j["metric_keys"] = keys.ok() ? json(*keys) : json::array();
  // Where its newest job runs: "local", or "slurm" with Slurm's job id.
  engine::StatusOr<JobRecord> job = store->LatestJob(id);
  if (job.ok()) {
    j["job_id"] = job->id;
    j["executor"] = job->executor;
    if (job->executor == "slurm")
      j["slurm_job_id"] = job->external_id.empty() ? json(nullptr) : json(job->external_id);
  }
  Ok(res, j);
}

// PATCH /api/v1/runs/{id}
void AnnotateRunRoute(RunStore* store, const HttpRequest& req, HttpResponse* res) {
  int64_t id;
  if (!ParseId(req.path_params[0], "id", &id, res)) return;
  const json body = json::parse(req.body, nullptr, false);
  if (body.is_discarded() || !body.is_object())
    return WriteError(res, 400, "invalid_argument",
                      "body must be {\"tags\": [...], \"note\": \"...\"}", "body");
  RunAnnotation annotation;
  for (const auto& [key, v] : body.items()) {
    if (key == "tags") {
      if (!v.is_array())
        return WriteError(res, 400, "invalid_argument", "must be a list of strings", key);
      std::vector<std::string> tags;
      for (size_t i = 0; i < v.size(); ++i) {
        if (!v[i].is_string())
          return WriteError(res, 400, "invalid_argument", "must be a string",
                            "tags[" + std::to_string(i) + "]");
        tags.push_back(v[i].get<std::string>());
      }
      annotation.tags = std::move(tags);
    } else if (key == "note") {
      if (!v.is_string()) return WriteError(res, 400, "invalid_argument", "must be a string", key);
      annotation.note = v.get<std::string>();
    } else {
      return WriteError(res, 400, "invalid_argument", "unknown field", key);
    }
  }
  const Status s = store->AnnotateRun(id, annotation);
  if (!s.ok()) return WriteStatus(res, s);
  auto run = store->GetRun(id);
  if (!run.ok()) return WriteStatus(res, run.status());
  Ok(res, RunJson(*run));
}

// GET /api/v1/tags
void ListTagsRoute(RunStore* store, const HttpRequest&, HttpResponse* res) {
  auto tags = store->ListTags();
  if (!tags.ok()) return WriteStatus(res, tags.status());
  json out = json::array();
  for (const auto& [tag, runs] : *tags) out.push_back({{"tag", tag}, {"runs", runs}});
  Ok(res, {{"tags", out}});
}

// DELETE /api/v1/runs/{id}
void DeleteRunRoute(RunStore* store, const HttpRequest& req, HttpResponse* res) {
  int64_t id;
  if (!ParseId(req.path_params[0], "id", &id, res)) return;
  auto run = store->GetRun(id);
  if (!run.ok()) return WriteStatus(res, run.status());
  if (run->status == "queued" || run->status == "running")
    return WriteError(res, 409, "conflict", "run is " + run->status + "; cancel its job first");
  const Status s = store->DeleteRun(id);
  if (!s.ok()) return WriteStatus(res, s);
  Ok(res, {{"id", id}, {"deleted", true}});
}

// POST /api/v1/runs/{id}/resume
void ResumeRunRoute(ServerApp* app, const HttpRequest& req, HttpResponse* res) {
  int64_t id;
  if (!ParseId(req.path_params[0], "id", &id, res)) return;
  auto job = app->Resume(id);
  if (!job.ok()) return WriteStatus(res, job.status());
  Ok(res, {{"id", *job}, {"run_id", id}, {"status", "queued"}}, 201);
}

// GET /api/v1/runs/{id}/metrics
void MetricsRoute(RunStore* store, const HttpRequest& req, HttpResponse* res) {
  int64_t id, since, max_points;
  if (!ParseId(req.path_params[0], "id", &id, res)) return;
  if (!QueryInt(req, "since", -1, (int64_t{1} << 53), -1, &since, res)) return;
  if (!QueryInt(req, "max_points", 2, 100000, 1000, &max_points, res)) return;
  if (!store->GetRun(id).ok())
    return WriteError(res, 404, "not_found", "no run " + std::to_string(id));
  std::vector<std::string> keys;
  std::stringstream ss(req.Query("keys"));
  std::string key;
  while (std::getline(ss, key, ','))
    if (!key.empty()) keys.push_back(key);
  if (keys.empty()) {
    auto all = store->MetricKeys(id);
    if (all.ok()) keys = *all;
  }
  if (keys.size() > 32) return WriteError(res, 400, "invalid_argument", "at most 32 keys", "keys");
  json series = json::object();
  for (const std::string& k : keys) {
    auto points = store->Metrics(id, k, since, static_cast<int>(max_points));
    if (!points.ok()) return WriteStatus(res, points.status());
    json steps = json::array(), values = json::array();
    for (const MetricPoint& p : *points) {
      steps.push_back(p.step);
      values.push_back(std::isfinite(p.value) ? json(p.value) : json(nullptr));
    }
    series[k] = {{"steps", steps}, {"values", values}};
  }
  Ok(res, {{"run_id", id}, {"series", series}});
}

// GET /api/v1/runs/{id}/episodes
void EpisodesRoute(RunStore* store, const HttpRequest& req, HttpResponse* res) {
  int64_t id, limit, offset;
  if (!ParseId(req.path_params[0], "id", &id, res)) return;
  if (!QueryInt(req, "limit", 1, 100000, 1000, &limit, res)) return;
  if (!QueryInt(req, "offset", 0, 1000000000, 0, &offset, res)) return;
  if (!store->GetRun(id).ok())
    return WriteError(res, 404, "not_found", "no run " + std::to_string(id));
  auto eps = store->Episodes(id, static_cast<int>(limit), static_cast<int>(offset));
  if (!eps.ok()) return WriteStatus(res, eps.status());
  json out = json::array();
  for (const std::string& e : *eps) out.push_back(json::parse(e, nullptr, false));
  Ok(res, {{"run_id", id}, {"episodes", out}});
}

// GET /api/v1/runs/{id}/trajectory
void TrajectoryRoute(RunStore* store, const HttpRequest& req, HttpResponse* res) {
  int64_t id, episode;
  if (!ParseId(req.path_params[0], "id", &id, res)) return;
  if (!req.HasQuery("episode"))
    return WriteError(res, 400, "invalid_argument", "episode is required", "episode");
  if (!QueryInt(req, "episode", 0, 1000000000, 0, &episode, res)) return;
  auto traj = store->Trajectory(id, episode);
  if (!traj.ok()) return WriteStatus(res, traj.status());
  WriteJson(res, 200, *traj);
}

// GET /api/v1/runs/{id}/report
void ReportRoute(RunStore* store, const HttpRequest& req, HttpResponse* res) {
  int64_t id;
  if (!ParseId(req.path_params[0], "id", &id, res)) return;
  auto report = BuildReport(store, id);
  if (!report.ok()) return WriteStatus(res, report.status());
  Ok(res, *report);
}

// GET /api/v1/runs/{id}/export
void ExportRoute(RunStore* store, const HttpRequest& req, HttpResponse* res) {
  int64_t id;
  if (!ParseId(req.path_params[0], "id", &id, res)) return;
  const std::string format = req.Query("format", "json");
  if (format != "csv" && format != "json")
    return WriteError(res, 400, "invalid_argument", "format must be csv or json", "format");
  if (format == "csv") {
    auto csv = ExportCsv(store, id);
    if (!csv.ok()) return WriteStatus(res, csv.status());
    res->status = 200;
    res->content_type = "text/csv";
    res->headers["Content-Disposition"] =
        "attachment; filename=\"run-" + std::to_string(id) + ".csv\"";
    res->body = *csv;
    return;
  }
  auto j = ExportJson(store, id);
  if (!j.ok()) return WriteStatus(res, j.status());
  Ok(res, *j);
}

// GET /api/v1/runs/{id}/model
void ModelRoute(RunStore* store, const HttpRequest& req, HttpResponse* res) {
  int64_t id;
  if (!ParseId(req.path_params[0], "id", &id, res)) return;
  auto bytes = store->GetModel(id);
  if (!bytes.ok())
    return WriteError(res, 404, "not_found", "run " + std::to_string(id) + " has no model");
  res->status = 200;
  res->content_type = "application/octet-stream";
  res->headers["Content-Disposition"] =
      "attachment; filename=\"run-" + std::to_string(id) + ".model\"";
  res->body.assign(bytes->begin(), bytes->end());
}

// What the run keeps: its model and latest checkpoint, each with its size and SHA-256 (so a
// file uploaded by a remote job can be checked against the one it wrote).
void ArtefactsRoute(RunStore* store, const HttpRequest& req, HttpResponse* res) {
  int64_t id;
  if (!ParseId(req.path_params[0], "id", &id, res)) return;
  engine::StatusOr<RunRecord> run = store->GetRun(id);
  if (!run.ok()) return WriteStatus(res, run.status());
  json out = {{"model", nullptr}, {"checkpoint", nullptr}};
  auto describe = [](const std::vector<uint8_t>& bytes) {
    return json{{"bytes", bytes.size()}, {"sha256", Sha256Hex(bytes.data(), bytes.size())}};
  };
  engine::StatusOr<std::vector<uint8_t>> model = store->GetModel(id);
  if (model.ok()) out["model"] = describe(*model);
  int64_t frames = 0;
  engine::StatusOr<std::vector<uint8_t>> ckpt = store->LatestCheckpoint(id, &frames);
  if (ckpt.ok()) {
    out["checkpoint"] = describe(*ckpt);
    out["checkpoint"]["frames"] = frames;
  }
  Ok(res, out);
}

}  // namespace

std::vector<Route> RunRoutes(ServerApp* app) {
  RunStore* store = app->store();
  auto runs_cache = std::make_shared<RunsListCache>();
  RouteList list;
  list.Add("GET", "/api/v1/runs", false,
           "List runs (filter by kind, status, name, tag, model, seed; paging)",
           [store, runs_cache](const HttpRequest& req, HttpResponse* res) {
             ListRunsRoute(store, runs_cache.get(), req, res);
           });
  list.Add("GET", "/api/v1/runs/{id}", false, "One run: config, status, summary",
           [store](const HttpRequest& req, HttpResponse* res) { GetRunRoute(store, req, res); });
  list.Add(
      "PATCH", "/api/v1/runs/{id}", true, "Set a run's tags and/or note (in any status)",
      [store](const HttpRequest& req, HttpResponse* res) { AnnotateRunRoute(store, req, res); });
  list.Add("GET", "/api/v1/tags", false, "Every tag in use, with its number of runs",
           [store](const HttpRequest& req, HttpResponse* res) { ListTagsRoute(store, req, res); });
  list.Add("DELETE", "/api/v1/runs/{id}", true, "Delete a finished run and all it owns",
           [store](const HttpRequest& req, HttpResponse* res) { DeleteRunRoute(store, req, res); });
  list.Add("POST", "/api/v1/runs/{id}/resume", true,
           "Resume an interrupted training from its checkpoint",
           [app](const HttpRequest& req, HttpResponse* res) { ResumeRunRoute(app, req, res); });
  list.Add("GET", "/api/v1/runs/{id}/metrics", false, "Series for plots, decimated server-side",
           [store](const HttpRequest& req, HttpResponse* res) { MetricsRoute(store, req, res); });
  list.Add("GET", "/api/v1/runs/{id}/episodes", false, "Finished episodes of a run",
           [store](const HttpRequest& req, HttpResponse* res) { EpisodesRoute(store, req, res); });
  list.Add(
      "GET", "/api/v1/runs/{id}/trajectory", false, "Per-step trajectory of one episode",
      [store](const HttpRequest& req, HttpResponse* res) { TrajectoryRoute(store, req, res); });
  list.Add("GET", "/api/v1/runs/{id}/report", false,
           "The CI artifact: config, summary, eval table, pass/fail",
           [store](const HttpRequest& req, HttpResponse* res) { ReportRoute(store, req, res); });
  list.Add("GET", "/api/v1/runs/{id}/export", false, "Episodes or the eval table as csv or json",
           [store](const HttpRequest& req, HttpResponse* res) { ExportRoute(store, req, res); });
  list.Add("GET", "/api/v1/runs/{id}/artefacts", false,
           "The run's model and latest checkpoint: sizes and SHA-256",
           [store](const HttpRequest& req, HttpResponse* res) { ArtefactsRoute(store, req, res); });
  list.Add("GET", "/api/v1/runs/{id}/model", false, "Download the trained model file",
           [store](const HttpRequest& req, HttpResponse* res) { ModelRoute(store, req, res); });
  return list.Take();
}

}  // namespace server
