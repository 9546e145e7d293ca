// The /sweeps routes: plan and launch a sweep (one job per grid point), list, read with its
// runs' status counts and the aggregate table over seeds, cancel, delete.
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "server/api/report.h"
#include "server/api/route_helpers.h"
#include "server/api/scenario_routes.h"
#include "server/api/sweep_aggregate.h"
#include "server/api/sweep_spec.h"
#include "server/app/server_app.h"
#include "server/jobs/job_protocol.h"

namespace server {
namespace {

using engine::Status;
using nlohmann::json;

// A sweep with its points, each with its run's name, status and progress, and the count of
// runs by status; "status" is the sweep's: running while any run is queued or running, else
// failed if any failed, cancelled if any was cancelled or interrupted, else succeeded.
// with_aggregate adds the aggregate table (sweep_aggregate.h), which reads every succeeded
// evaluation's rows: GET /sweeps/{id} shows it, the list and the checks need only the counts.
json SweepJson(const SweepRecord& sweep, RunStore* store, bool with_aggregate) {
  json points = json::array();
  std::map<std::string, int> counts;
  std::vector<AggregatePoint> aggregate_points;
  for (const SweepPointRecord& p : sweep.points) {
    json point = {{"idx", p.idx}, {"values", json::parse(p.values_json, nullptr, false)}};
    point["run_id"] = p.run_id ? json(*p.run_id) : json(nullptr);
    AggregatePoint agg;
    agg.values = point["values"];
    std::string status = "deleted";
    if (p.run_id) {
      engine::StatusOr<RunRecord> run = store->GetRun(*p.run_id);
      if (run.ok()) {
        status = run->status;
        point["name"] = run->name;
        point["progress"] = run->progress;
        point["summary"] = json::parse(run->summary_json, nullptr, false);
        agg.run_id = run->id;
        agg.summary = point["summary"];
        if (with_aggregate && sweep.kind == "eval" && status == "succeeded")
          agg.eval_rows = EvalTableRows(store, run->id);
      }
    }
    point["status"] = status;
    agg.status = status;
    ++counts[status];
    points.push_back(std::move(point));
    aggregate_points.push_back(std::move(agg));
  }
  auto any = [&counts](const char* status) { return counts.count(status) > 0; };
  const char* overall = any("queued") || any("running")          ? "running"
                        : any("failed")                          ? "failed"
                        : any("cancelled") || any("interrupted") ? "cancelled"
                                                                 : "succeeded";
  json out = {{"id", sweep.id},
              {"name", sweep.name},
              {"kind", sweep.kind},
              {"executor", sweep.executor},
              {"base", json::parse(sweep.base_json, nullptr, false)},
              {"grid", json::parse(sweep.grid_json, nullptr, false)},
              {"created_at", sweep.created_at},
              {"status", overall},
              {"status_counts", counts},
              {"points", points}};
  if (with_aggregate) {
    out["aggregate"] = SweepAggregate(sweep.kind, out["grid"], aggregate_points);
  }
  return out;
}

// POST /api/v1/sweeps
void LaunchSweepRoute(ServerApp* app, const HttpRequest& req, HttpResponse* res) {
  // A saved scenario named in the base is copied in first, as for a single job.
  json body = json::parse(req.body, nullptr, false);
  if (body.is_object() && body.contains("base") && body["base"].is_object()) {
    json wrapped = {{"config", body["base"]}};
    const Status resolved = ResolveScenarioName(app->scenarios(), &wrapped);
    if (!resolved.ok()) {
      const std::string field = resolved.field().rfind("config.", 0) == 0
                                    ? "base." + resolved.field().substr(7)
                                    : resolved.field();
      return WriteError(res, 400, "invalid_argument", resolved.message(), field);
    }
    body["base"] = wrapped["config"];
  }
  engine::StatusOr<SweepPlan> plan =
      PlanSweep(body.is_discarded() ? req.body : body.dump(),
                static_cast<size_t>(app->options().max_sweep_points));
  if (!plan.ok()) return WriteStatus(res, plan.status());
  if (plan->executor == "slurm" && !app->has_slurm()) {
    RefuseField(res, "executor",
                "this server has no Slurm executor (start it with --executor-config FILE)");
    return;
  }
  engine::StatusOr<int64_t> id = app->LaunchSweep(*plan);
  if (!id.ok()) return WriteStatus(res, id.status());
  engine::StatusOr<SweepRecord> sweep = app->sweeps()->Get(*id);
  if (!sweep.ok()) return WriteStatus(res, sweep.status());
  Ok(res, SweepJson(*sweep, app->store(), /*with_aggregate=*/true), 201);
}

// GET /api/v1/sweeps
void ListSweepsRoute(ServerApp* app, const HttpRequest& req, HttpResponse* res) {
  int64_t limit;
  if (!QueryInt(req, "limit", 1, 500, 50, &limit, res)) return;
  engine::StatusOr<std::vector<SweepRecord>> sweeps = app->sweeps()->List(static_cast<int>(limit));
  if (!sweeps.ok()) return WriteStatus(res, sweeps.status());
  json out = json::array();
  for (const SweepRecord& s : *sweeps) {
    json j = SweepJson(s, app->store(), /*with_aggregate=*/false);
    j.erase("points");  // the list shows counts; GET /sweeps/{id} has the points
    j["points_total"] = s.points.size();
    out.push_back(std::move(j));
  }
  Ok(res, {{"sweeps", out}});
}

// GET /api/v1/sweeps/{id}
void GetSweepRoute(ServerApp* app, const HttpRequest& req, HttpResponse* res) {
  int64_t id;
  if (!ParseId(req.path_params[0], "id", &id, res)) return;
  engine::StatusOr<SweepRecord> sweep = app->sweeps()->Get(id);
  if (!sweep.ok()) return WriteStatus(res, sweep.status());
  Ok(res, SweepJson(*sweep, app->store(), /*with_aggregate=*/true));
}

// POST /api/v1/sweeps/{id}/cancel
void CancelSweepRoute(ServerApp* app, const HttpRequest& req, HttpResponse* res) {
  int64_t id;
  if (!ParseId(req.path_params[0], "id", &id, res)) return;
  engine::StatusOr<int> cancelled = app->CancelSweep(id);
  if (!cancelled.ok()) return WriteStatus(res, cancelled.status());
  Ok(res, {{"id", id}, {"cancelled_jobs", *cancelled}});
}

// DELETE /api/v1/sweeps/{id}: the sweep's record; its runs stay, as runs of their own.
void DeleteSweepRoute(ServerApp* app, const HttpRequest& req, HttpResponse* res) {
  int64_t id;
  if (!ParseId(req.path_params[0], "id", &id, res)) return;
  engine::StatusOr<SweepRecord> sweep = app->sweeps()->Get(id);
  if (!sweep.ok()) return WriteStatus(res, sweep.status());
  if (SweepJson(*sweep, app->store(), /*with_aggregate=*/false)["status"] == "running") {
    return WriteError(res, 409, "conflict", "sweep is running; cancel it first");
  }
  const Status s = app->sweeps()->Delete(id);
  if (!s.ok()) return WriteStatus(res, s);
  Ok(res, {{"id", id}, {"deleted", true}});
}

}  // namespace

std::vector<Route> SweepRoutes(ServerApp* app) {
  RouteList list;
  list.Add("POST", "/api/v1/sweeps", true, "Launch a sweep: one job per point of a grid",
           [app](const HttpRequest& req, HttpResponse* res) { LaunchSweepRoute(app, req, res); });
  list.Add("GET", "/api/v1/sweeps", false, "List sweeps, newest first, with status counts",
           [app](const HttpRequest& req, HttpResponse* res) { ListSweepsRoute(app, req, res); });
  list.Add("GET", "/api/v1/sweeps/{id}", false, "One sweep: its points and their runs",
           [app](const HttpRequest& req, HttpResponse* res) { GetSweepRoute(app, req, res); });
  list.Add("POST", "/api/v1/sweeps/{id}/cancel", true, "Cancel every active job of a sweep",
           [app](const HttpRequest& req, HttpResponse* res) { CancelSweepRoute(app, req, res); });
  list.Add("DELETE", "/api/v1/sweeps/{id}", true, "Delete a finished sweep (its runs stay)",
           [app](const HttpRequest& req, HttpResponse* res) { DeleteSweepRoute(app, req, res); });
  return list.Take();
}

}  // namespace server
