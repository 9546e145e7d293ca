// The /api/v1 route table: parse -> call -> format, nothing else. Every resource has one path.
#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>

#include <nlohmann/json.hpp>

#include "api/openapi_doc.h"
#include "api/report.h"
#include "api/scenario_routes.h"
#include "app/server_app.h"
#include "engine/version.h"

namespace server {
namespace {

using engine::Status;
using nlohmann::json;

// A positive integer path or query value, or a 400/404 written into `res`.
bool ParseId(const std::string& text, const std::string& field, int64_t* out, HttpResponse* res,
             int status_on_error = 404) {
  if (text.empty() || text.size() > 18 ||
      !std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; })) {
    WriteError(res, status_on_error, status_on_error == 404 ? "not_found" : "invalid_argument",
               field + " must be a positive integer", field);
    return false;
  }
  *out = std::stoll(text);
  if (*out <= 0) {
    WriteError(res, status_on_error, "invalid_argument", field + " must be positive", field);
    return false;
  }
  return true;
}

// An integer query parameter in [lo, hi]; absent -> fallback.
bool QueryInt(const HttpRequest& req, const std::string& key, int64_t lo, int64_t hi,
              int64_t fallback, int64_t* out, HttpResponse* res) {
  if (!req.HasQuery(key)) {
    *out = fallback;
    return true;
  }
  const std::string v = req.Query(key);
  char* end = nullptr;
  errno = 0;
  const long long x = std::strtoll(v.c_str(), &end, 10);
  if (v.empty() || *end != '\0' || errno != 0 || x < lo || x > hi) {
    WriteError(
        res, 400, "invalid_argument",
        key + " must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]",
        key);
    return false;
  }
  *out = x;
  return true;
}

json JobJson(const JobRecord& job, const RunRecord* run) {
  json j = {{"id", job.id},
            {"run_id", job.run_id},
            {"status", job.status},
            {"resume", job.resume},
            {"created_at", job.created_at}};
  j["error"] = job.error.empty() ? json(nullptr) : json(job.error);
  j["exit_code"] = job.exit_code ? json(*job.exit_code) : json(nullptr);
  j["pid"] = job.pid ? json(*job.pid) : json(nullptr);
  j["started_at"] = job.started_at.empty() ? json(nullptr) : json(job.started_at);
  j["finished_at"] = job.finished_at.empty() ? json(nullptr) : json(job.finished_at);
  if (run != nullptr) {
    j["kind"] = run->kind;
    j["name"] = run->name;
    j["progress"] = run->progress;
    j["outcome"] = run->outcome.empty() ? json(nullptr) : json(run->outcome);
  }
  return j;
}

void Ok(HttpResponse* res, const json& body, int status = 200) {
  WriteJson(res, status, body.dump());
}

// Recent GET /runs answers keyed by their query, valid while the store's version is unchanged:
// dashboards and CI poll the same listing far more often than runs change.
class RunsListCache {
 public:
  using Body = std::shared_ptr<const std::string>;
  // Only a pointer is copied under the lock: with 32 workers on 2 cores a thread preempted while
  // holding it would stall every other reader (measured as a p99 of tens of ms).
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

}  // namespace

std::vector<Route> ApiRoutes(ServerApp* app) {
  RunStore* store = app->store();
  std::vector<Route> routes;
  auto runs_cache = std::make_shared<RunsListCache>();
  auto add = [&](const char* method, const char* pattern, bool mutating, const char* summary,
                 HttpHandler h) {
    routes.push_back({method, pattern, std::move(h), mutating, summary});
  };

  add("POST", "/api/v1/jobs", true, "Launch a train, eval or flight job",
      [app](const HttpRequest& req, HttpResponse* res) {
        // A saved scenario named in the config is copied in first, so what is validated and
        // stored is the map itself.
        json body = json::parse(req.body, nullptr, false);
        const Status resolved = ResolveScenarioName(app->scenarios(), &body);
        if (!resolved.ok()) return WriteStatus(res, resolved);
        engine::StatusOr<JobRequest> request =
            ParseJobRequest(body.is_discarded() ? req.body : body.dump());
        if (!request.ok()) return WriteStatus(res, request.status());
        engine::StatusOr<std::pair<int64_t, int64_t>> ids = app->Launch(*request);
        if (!ids.ok()) return WriteStatus(res, ids.status());
        Ok(res, {{"id", ids->first}, {"run_id", ids->second}, {"status", "queued"}}, 201);
      });
  add("GET", "/api/v1/jobs", false, "List jobs, newest first",
      [store](const HttpRequest& req, HttpResponse* res) {
        int64_t limit;
        if (!QueryInt(req, "limit", 1, 500, 50, &limit, res)) return;
        engine::StatusOr<std::vector<JobRecord>> jobs = store->ListJobs(static_cast<int>(limit));
        if (!jobs.ok()) return WriteStatus(res, jobs.status());
        json out = json::array();
        for (const JobRecord& j : *jobs) {
          engine::StatusOr<RunRecord> run = store->GetRun(j.run_id);
          out.push_back(JobJson(j, run.ok() ? &run.value() : nullptr));
        }
        Ok(res, {{"jobs", out}});
      });
  add("GET", "/api/v1/jobs/{id}", false, "One job; ?wait=SECONDS blocks until it ends",
      [app, store](const HttpRequest& req, HttpResponse* res) {
        int64_t id, wait;
        if (!ParseId(req.path_params[0], "id", &id, res)) return;
        if (!QueryInt(req, "wait", 0, 3600, 0, &wait, res)) return;
        if (!store->GetJob(id).ok())
          return WriteError(res, 404, "not_found", "no job " + std::to_string(id));
        if (wait > 0) app->WaitJob(id, static_cast<double>(wait));
        engine::StatusOr<JobRecord> job = store->GetJob(id);
        if (!job.ok()) return WriteStatus(res, job.status());
        engine::StatusOr<RunRecord> run = store->GetRun(job->run_id);
        Ok(res, JobJson(*job, run.ok() ? &run.value() : nullptr));
      });
  add("POST", "/api/v1/jobs/{id}/cancel", true, "Cancel a queued or running job",
      [app](const HttpRequest& req, HttpResponse* res) {
        int64_t id;
        if (!ParseId(req.path_params[0], "id", &id, res)) return;
        const Status s = app->Cancel(id);
        if (!s.ok()) return WriteStatus(res, s);
        Ok(res, {{"id", id}, {"status", "cancelling"}}, 202);
      });
  add("POST", "/api/v1/jobs/{id}/command", true,
      "Send a flight command (land, estop, set_alpha, ...)",
      [app](const HttpRequest& req, HttpResponse* res) {
        int64_t id;
        if (!ParseId(req.path_params[0], "id", &id, res)) return;
        const json cmd = json::parse(req.body, nullptr, false);
        if (cmd.is_discarded() || !cmd.is_object() || !cmd.contains("op") || !cmd["op"].is_string())
          return WriteError(res, 400, "invalid_argument",
                            "body must be {\"op\": ..., \"value\": ...}", "op");
        static const char* kOps[] = {"land",    "estop",      "set_alpha",
                                     "set_eta", "resume_art", "keepalive"};
        const std::string op = cmd["op"];
        if (std::find(std::begin(kOps), std::end(kOps), op) == std::end(kOps))
          return WriteError(res, 400, "invalid_argument", "unknown op \"" + op + "\"", "op");
        if (op == "set_alpha" || op == "set_eta") {
          const double lo = op == "set_alpha" ? 0.01 : 0.0, hi = op == "set_alpha" ? 1.0 : 100.0;
          if (!cmd.contains("value") || !cmd["value"].is_number() ||
              !std::isfinite(cmd["value"].get<double>()) || cmd["value"].get<double>() < lo ||
              cmd["value"].get<double>() > hi)
            return WriteError(res, 400, "invalid_argument",
                              op + " needs a number value in [" +
                                  (op == "set_alpha" ? "0.01, 1" : "0, 100") + "]",
                              "value");
        }
        const Status s = app->Command(id, cmd);
        if (!s.ok()) return WriteStatus(res, s);
        Ok(res, {{"id", id}, {"accepted", op}}, 202);
      });

  add("GET", "/api/v1/runs", false,
      "List runs (filter by kind, status, name, tag, model, seed; paging)",
      [store, runs_cache](const HttpRequest& req, HttpResponse* res) {
        RunQuery q;
        q.kind = req.Query("kind");
        q.status = req.Query("status");
        q.name = req.Query("name");
        q.tag = req.Query("tag");
        static const char* kKinds[] = {"", "train", "eval", "flight"};
        static const char* kStatuses[] = {"",       "queued",    "running",    "succeeded",
                                          "failed", "cancelled", "interrupted"};
        if (std::find(std::begin(kKinds), std::end(kKinds), q.kind) == std::end(kKinds))
          return WriteError(res, 400, "invalid_argument", "kind must be train, eval or flight",
                            "kind");
        if (std::find(std::begin(kStatuses), std::end(kStatuses), q.status) == std::end(kStatuses))
          return WriteError(res, 400, "invalid_argument", "unknown status", "status");
        if (q.name.size() > 200)
          return WriteError(res, 400, "invalid_argument", "name is too long", "name");
        if (q.tag.size() > static_cast<size_t>(kMaxTagChars))
          return WriteError(res, 400, "invalid_argument", "tag is too long", "tag");
        q.model = req.Query("model");
        if (q.model.size() > 200)
          return WriteError(res, 400, "invalid_argument", "model is too long", "model");
        if (req.HasQuery("seed")) {
          int64_t seed;
          if (!QueryInt(req, "seed", 0, int64_t{1} << 62, 0, &seed, res)) return;
          q.seed = seed;
        }
        int64_t limit, offset;
        if (!QueryInt(req, "limit", 1, 500, 50, &limit, res)) return;
        if (!QueryInt(req, "offset", 0, 1000000000, 0, &offset, res)) return;
        q.limit = static_cast<int>(limit);
        q.offset = static_cast<int>(offset);
        // Read the version before the listing: a change committed meanwhile bumps it past this
        // entry, so a cached answer is never older than the version it is served for.
        const uint64_t version = store->version();
        const std::string key = q.kind + '\n' + q.status + '\n' + q.name + '\n' + q.tag + '\n' +
                                q.model + '\n' + (q.seed ? std::to_string(*q.seed) : "-") + '\n' +
                                std::to_string(limit) + '\n' + std::to_string(offset);
        if (RunsListCache::Body cached = runs_cache->Get(key, version))
          return WriteJson(res, 200, *cached);
        auto runs = store->ListRuns(q);
        if (!runs.ok()) return WriteStatus(res, runs.status());
        std::string body = "{\"runs\":[";
        for (size_t i = 0; i < runs->first.size(); ++i) {
          if (i > 0) body += ',';
          body += RunListItemJson(runs->first[i]);
        }
        body += "],\"total\":" + std::to_string(runs->second) +
                ",\"limit\":" + std::to_string(limit) + ",\"offset\":" + std::to_string(offset) +
                "}";
        runs_cache->Put(key, version, std::make_shared<const std::string>(body));
        WriteJson(res, 200, body);
      });
  add("GET", "/api/v1/runs/{id}", false, "One run: config, status, summary",
      [store](const HttpRequest& req, HttpResponse* res) {
        int64_t id;
        if (!ParseId(req.path_params[0], "id", &id, res)) return;
        auto run = store->GetRun(id);
        if (!run.ok()) return WriteStatus(res, run.status());
        json j = RunJson(*run);
        auto keys = store->MetricKeys(id);
        j["metric_keys"] = keys.ok() ? json(*keys) : json::array();
        Ok(res, j);
      });
  add("PATCH", "/api/v1/runs/{id}", true, "Set a run's tags and/or note (in any status)",
      [store](const HttpRequest& req, HttpResponse* res) {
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
            if (!v.is_string())
              return WriteError(res, 400, "invalid_argument", "must be a string", key);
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
      });
  add("GET", "/api/v1/tags", false, "Every tag in use, with its number of runs",
      [store](const HttpRequest&, HttpResponse* res) {
        auto tags = store->ListTags();
        if (!tags.ok()) return WriteStatus(res, tags.status());
        json out = json::array();
        for (const auto& [tag, runs] : *tags) out.push_back({{"tag", tag}, {"runs", runs}});
        Ok(res, {{"tags", out}});
      });
  add("DELETE", "/api/v1/runs/{id}", true, "Delete a finished run and all it owns",
      [store](const HttpRequest& req, HttpResponse* res) {
        int64_t id;
        if (!ParseId(req.path_params[0], "id", &id, res)) return;
        auto run = store->GetRun(id);
        if (!run.ok()) return WriteStatus(res, run.status());
        if (run->status == "queued" || run->status == "running")
          return WriteError(res, 409, "conflict",
                            "run is " + run->status + "; cancel its job first");
        const Status s = store->DeleteRun(id);
        if (!s.ok()) return WriteStatus(res, s);
        Ok(res, {{"id", id}, {"deleted", true}});
      });
  add("POST", "/api/v1/runs/{id}/resume", true,
      "Resume an interrupted training from its checkpoint",
      [app](const HttpRequest& req, HttpResponse* res) {
        int64_t id;
        if (!ParseId(req.path_params[0], "id", &id, res)) return;
        auto job = app->Resume(id);
        if (!job.ok()) return WriteStatus(res, job.status());
        Ok(res, {{"id", *job}, {"run_id", id}, {"status", "queued"}}, 201);
      });
  add("GET", "/api/v1/runs/{id}/metrics", false, "Series for plots, decimated server-side",
      [store](const HttpRequest& req, HttpResponse* res) {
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
        if (keys.size() > 32)
          return WriteError(res, 400, "invalid_argument", "at most 32 keys", "keys");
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
      });
  add("GET", "/api/v1/runs/{id}/episodes", false, "Finished episodes of a run",
      [store](const HttpRequest& req, HttpResponse* res) {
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
      });
  add("GET", "/api/v1/runs/{id}/trajectory", false, "Per-step trajectory of one episode",
      [store](const HttpRequest& req, HttpResponse* res) {
        int64_t id, episode;
        if (!ParseId(req.path_params[0], "id", &id, res)) return;
        if (!req.HasQuery("episode"))
          return WriteError(res, 400, "invalid_argument", "episode is required", "episode");
        if (!QueryInt(req, "episode", 0, 1000000000, 0, &episode, res)) return;
        auto traj = store->Trajectory(id, episode);
        if (!traj.ok()) return WriteStatus(res, traj.status());
        WriteJson(res, 200, *traj);
      });
  add("GET", "/api/v1/runs/{id}/report", false,
      "The CI artifact: config, summary, eval table, pass/fail",
      [store](const HttpRequest& req, HttpResponse* res) {
        int64_t id;
        if (!ParseId(req.path_params[0], "id", &id, res)) return;
        auto report = BuildReport(store, id);
        if (!report.ok()) return WriteStatus(res, report.status());
        Ok(res, *report);
      });
  add("GET", "/api/v1/runs/{id}/export", false, "Episodes or the eval table as csv or json",
      [store](const HttpRequest& req, HttpResponse* res) {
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
      });
  add("GET", "/api/v1/runs/{id}/model", false, "Download the trained model file",
      [store](const HttpRequest& req, HttpResponse* res) {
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
      });
  add("GET", "/api/v1/compare", false, "Several runs side by side (?runs=1,2,3)",
      [store](const HttpRequest& req, HttpResponse* res) {
        std::vector<int64_t> ids;
        std::stringstream ss(req.Query("runs"));
        std::string item;
        while (std::getline(ss, item, ',')) {
          int64_t id;
          if (!ParseId(item, "runs", &id, res, 400)) return;
          ids.push_back(id);
        }
        if (ids.empty() || ids.size() > 16)
          return WriteError(res, 400, "invalid_argument", "runs must list 1 to 16 run ids", "runs");
        auto cmp = Compare(store, ids);
        if (!cmp.ok()) return WriteStatus(res, cmp.status());
        Ok(res, *cmp);
      });
  add("GET", "/api/v1/health", false, "Liveness and versions",
      [app](const HttpRequest&, HttpResponse* res) {
        Ok(res, {{"status", "ok"},
                 {"version", engine::Version()},
                 {"build", engine::BuildRevision()},
                 {"ws_port", app->ws_port()},
                 {"started_at_unix", app->started_at_unix()}});
      });
  add("GET", "/api/v1/metrics", false, "Prometheus text: jobs, events/s, WS clients, latency",
      [app](const HttpRequest&, HttpResponse* res) {
        res->status = 200;
        res->content_type = "text/plain; version=0.0.4";
        res->body = app->PrometheusText();
      });
  add("GET", "/api/v1/openapi.json", false, "This API as an OpenAPI 3 document",
      [app](const HttpRequest&, HttpResponse* res) {
        (void)app;
        WriteJson(res, 200, OpenApiDocument());
      });
  for (Route& r : ScenarioRoutes(app)) routes.push_back(std::move(r));
  return routes;
}

}  // namespace server
