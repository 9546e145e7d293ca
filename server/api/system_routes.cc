// The routes about the server itself and across runs: compare, health, Prometheus metrics, the
// OpenAPI document.
#include <sstream>

#include <nlohmann/json.hpp>

#include "engine/version.h"
#include "server/api/openapi_doc.h"
#include "server/api/report.h"
#include "server/api/route_helpers.h"
#include "server/app/server_app.h"

namespace server {
namespace {

using engine::Status;
using nlohmann::json;

}  // namespace

std::vector<Route> SystemRoutes(ServerApp* app) {
  RunStore* store = app->store();
  RouteList list;
  list.Add("GET", "/api/v1/compare", false, "Several runs side by side (?runs=1,2,3)",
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
               return WriteError(res, 400, "invalid_argument", "runs must list 1 to 16 run ids",
                                 "runs");
             auto cmp = Compare(store, ids);
             if (!cmp.ok()) return WriteStatus(res, cmp.status());
             Ok(res, *cmp);
           });
  list.Add("GET", "/api/v1/health", false, "Liveness and versions",
           [app](const HttpRequest&, HttpResponse* res) {
             Ok(res, {{"status", "ok"},
                      {"version", engine::Version()},
                      {"build", engine::BuildRevision()},
                      {"ws_port", app->ws_port()},
                      {"started_at_unix", app->started_at_unix()}});
           });
  list.Add("GET", "/api/v1/metrics", false, "Prometheus text: jobs, events/s, WS clients, latency",
           [app](const HttpRequest&, HttpResponse* res) {
             res->status = 200;
             res->content_type = "text/plain; version=0.0.4";
             res->body = app->PrometheusText();
           });
  list.Add("GET", "/api/v1/openapi.json", false, "This API as an OpenAPI 3 document",
           [app](const HttpRequest&, HttpResponse* res) {
             (void)app;
             WriteJson(res, 200, OpenApiJson());
           });
  return list.Take();
}

}  // namespace server
