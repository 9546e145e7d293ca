// What every route file shares: integers from the path or the query (or the 400 / 404 that
// names them), a JSON reply, and the table a file adds its routes to. Each file holds the routes
// of one resource (job_routes.cc, remote_job_routes.cc, run_routes.cc, scenario_routes.cc,
// sweep_routes.cc, system_routes.cc);
// ApiRoutes (routes.cc) joins them into the server's one table.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "server/http/http_server.h"
#include "server/http/http_types.h"

namespace server {

class ServerApp;

// A positive integer path or query value, or a 400/404 written into `res`.
bool ParseId(const std::string& text, const std::string& field, int64_t* out, HttpResponse* res,
             int status_on_error = 404);
// An integer query parameter in [lo, hi]; absent -> fallback.
bool QueryInt(const HttpRequest& req, const std::string& key, int64_t lo, int64_t hi,
              int64_t fallback, int64_t* out, HttpResponse* res);
void Ok(HttpResponse* res, const nlohmann::json& body, int status = 200);
// Writes the 400 invalid_argument naming `field`; returns false, for a reader to return.
bool RefuseField(HttpResponse* res, const std::string& field, const std::string& message);

// Collects one file's routes.
class RouteList {
 public:
  void Add(const char* method, const char* pattern, bool mutating, const char* summary,
           HttpHandler handler) {
    routes_.push_back({method, pattern, std::move(handler), mutating, summary});
  }
  // A route a remote job calls with its own token (Route::job_token).
  void AddForJobs(const char* method, const char* pattern, const char* summary,
                  HttpHandler handler) {
    routes_.push_back({method, pattern, std::move(handler), std::string(method) != "GET", summary,
                       /*job_token=*/true});
  }
  std::vector<Route> Take() { return std::move(routes_); }

 private:
  std::vector<Route> routes_;
};

std::vector<Route> JobRoutes(ServerApp* app);    // /jobs: launch, list, wait, cancel, command
std::vector<Route> RunRoutes(ServerApp* app);    // /runs, /tags: the stored runs and their data
std::vector<Route> SweepRoutes(ServerApp* app);  // /sweeps: grids of jobs
// /jobs/{id}/lines, /uploads, /inputs: what a job running elsewhere (Slurm) sends and fetches
std::vector<Route> RemoteJobRoutes(ServerApp* app);
std::vector<Route> SystemRoutes(ServerApp* app);  // /compare, /health, /metrics, /openapi.json

}  // namespace server
