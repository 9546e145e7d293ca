// The /jobs routes: launch (a saved scenario's map copied in first), list, wait, cancel, and
// the commands of a live flight.
#include <algorithm>
#include <cmath>
#include <iterator>

#include <nlohmann/json.hpp>

#include "engine/json/field_table.h"
#include "engine/rl/risk.h"
#include "lab/flight/flight_config.h"
#include "server/api/job_spec.h"
#include "server/api/route_helpers.h"
#include "server/api/scenario_routes.h"
#include "server/app/server_app.h"

namespace server {
namespace {

using engine::Status;
using nlohmann::json;

json JobJson(const JobRecord& job, const RunRecord* run) {
  json j = {{"id", job.id},
            {"run_id", job.run_id},
            {"status", job.status},
            {"resume", job.resume},
            {"created_at", job.created_at}};
  j["error"] = job.error.empty() ? json(nullptr) : json(job.error);
  j["exit_code"] = job.exit_code ? json(*job.exit_code) : json(nullptr);
  j["pid"] = job.pid ? json(*job.pid) : json(nullptr);
  j["executor"] = job.executor;
  if (job.executor == "slurm")
    j["slurm_job_id"] = job.external_id.empty() ? json(nullptr) : json(job.external_id);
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

}  // namespace

std::vector<Route> JobRoutes(ServerApp* app) {
  RunStore* store = app->store();
  RouteList list;
  list.Add("POST", "/api/v1/jobs", true, "Launch a train, eval or flight job",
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
  list.Add("GET", "/api/v1/jobs", false, "List jobs, newest first",
           [store](const HttpRequest& req, HttpResponse* res) {
             int64_t limit;
             if (!QueryInt(req, "limit", 1, 500, 50, &limit, res)) return;
             engine::StatusOr<std::vector<JobRecord>> jobs =
                 store->ListJobs(static_cast<int>(limit));
             if (!jobs.ok()) return WriteStatus(res, jobs.status());
             json out = json::array();
             for (const JobRecord& j : *jobs) {
               engine::StatusOr<RunRecord> run = store->GetRun(j.run_id);
               out.push_back(JobJson(j, run.ok() ? &run.value() : nullptr));
             }
             Ok(res, {{"jobs", out}});
           });
  list.Add("GET", "/api/v1/jobs/{id}", false, "One job; ?wait=SECONDS blocks until it ends",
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
  list.Add("POST", "/api/v1/jobs/{id}/cancel", true, "Cancel a queued or running job",
           [app](const HttpRequest& req, HttpResponse* res) {
             int64_t id;
             if (!ParseId(req.path_params[0], "id", &id, res)) return;
             const Status s = app->Cancel(id);
             if (!s.ok()) return WriteStatus(res, s);
             Ok(res, {{"id", id}, {"status", "cancelling"}}, 202);
           });
  list.Add(
      "POST", "/api/v1/jobs/{id}/command", true,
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
          // The flight config's own limits: alpha in [kMinFlightAlpha, 1], eta EWAF's (0, max].
          const bool alpha = op == "set_alpha";
          const double lo = alpha ? static_cast<double>(flight::kMinFlightAlpha) : 0.0;
          const double hi = alpha ? 1.0 : static_cast<double>(engine::kEwafEtaMax);
          const bool lo_open = !alpha;
          const bool ok =
              cmd.contains("value") && cmd["value"].is_number() &&
              std::isfinite(cmd["value"].get<double>()) && cmd["value"].get<double>() <= hi &&
              (lo_open ? cmd["value"].get<double>() > lo : cmd["value"].get<double>() >= lo);
          if (!ok)
            return WriteError(
                res, 400, "invalid_argument",
                op + " needs a number value in " + engine::json_fields::RangeText(lo, hi, lo_open),
                "value");
        }
        const Status s = app->Command(id, cmd);
        if (!s.ok()) return WriteStatus(res, s);
        Ok(res, {{"id", id}, {"accepted", op}}, 202);
      });
  return list.Take();
}

}  // namespace server
