// The routes a job running elsewhere (a Slurm node) calls, each with the job's own bearer token:
// numbered batches of its JSON lines (its events and heartbeats) and its end, chunks of the
// files it uploads, and the inputs it downloads. A wrong or missing token is a 401, a job that
// has ended a 409; nothing of a refused call is stored.
#include <regex>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/blob.h"
#include "server/api/route_helpers.h"
#include "server/app/server_app.h"
#include "server/jobs/job_protocol.h"
#include "server/jobs/job_token.h"

namespace server {
namespace {

using nlohmann::json;

constexpr size_t kMaxLinesPerBatch = 10000;

// The job in the path, when the request carries its token and it is still active.
bool AuthoriseJob(ServerApp* app, const HttpRequest& req, int64_t* job_id, HttpResponse* res) {
  if (!ParseId(req.path_params.at(0), "id", job_id, res)) return false;
  engine::StatusOr<JobRecord> job = app->store()->GetJob(*job_id);
  if (!job.ok()) {
    WriteStatus(res, job.status());
    return false;
  }
  engine::StatusOr<std::string> digest = app->store()->JobTokenSha256(*job_id);
  const std::string header = req.Header("authorization");
  const std::string prefix = "Bearer ";
  const bool bearer = header.rfind(prefix, 0) == 0;
  if (!digest.ok() || digest->empty() || !bearer ||
      !SameDigest(*digest, Sha256Hex(header.substr(prefix.size())))) {
    WriteError(res, 401, "unauthorized",
               "this call needs the job's own token: Authorization: Bearer <job token>");
    return false;
  }
  if (job_protocol::IsTerminalStatusName(job->status)) {
    WriteError(res, 409, "failed_precondition",
               "job " + std::to_string(*job_id) + " has ended (" + job->status + ")");
    return false;
  }
  return true;
}

// POST /api/v1/jobs/{id}/lines {"first": N, "lines": ["{...}", ...], "exit": {"code", "error"}}
void LinesRoute(ServerApp* app, const HttpRequest& req, HttpResponse* res) {
  int64_t job_id = 0;
  if (!AuthoriseJob(app, req, &job_id, res)) return;
  const json body = json::parse(req.body, nullptr, false);
  if (!body.is_object()) return (void)RefuseField(res, "body", "must be a JSON object");
  for (const auto& [key, v] : body.items())
    if (key != "first" && key != "lines" && key != "exit")
      return (void)RefuseField(res, key, "unknown field");
  if (!body.contains("first") || !body["first"].is_number_integer() || body["first"] < 0)
    return (void)RefuseField(res, "first", "must be an integer >= 0 (the first line's number)");
  const json lines = body.value("lines", json::array());
  if (!lines.is_array() || lines.size() > kMaxLinesPerBatch)
    return (void)RefuseField(
        res, "lines",
        "must be an array of at most " + std::to_string(kMaxLinesPerBatch) + " strings");
  std::vector<std::string> text;
  for (size_t i = 0; i < lines.size(); ++i) {
    if (!lines[i].is_string())
      return (void)RefuseField(res, "lines[" + std::to_string(i) + "]", "must be a string");
    text.push_back(lines[i].get<std::string>());
  }
  std::optional<RelayExit> exit;
  if (body.contains("exit")) {
    const json& e = body["exit"];
    if (!e.is_object() || !e.contains("code") || !e["code"].is_number_integer() ||
        (e.contains("error") && !e["error"].is_string()))
      return (void)RefuseField(res, "exit", "must be {\"code\": integer, \"error\": string}");
    exit = RelayExit{e["code"].get<int>(), e.value("error", std::string())};
  }
  engine::StatusOr<int64_t> taken =
      app->IngestRemoteLines(job_id, body["first"].get<int64_t>(), text, exit);
  if (!taken.ok()) return WriteStatus(res, taken.status());
  Ok(res, {{"lines_received", *taken}});
}

bool UploadName(const std::string& name) {
  static const std::regex pattern("^[A-Za-z0-9][A-Za-z0-9._-]{0,63}$");
  return std::regex_match(name, pattern) && name.find("..") == std::string::npos;
}

// PUT /api/v1/jobs/{id}/uploads/{name}?offset=N, the chunk as the body
void UploadRoute(ServerApp* app, const HttpRequest& req, HttpResponse* res) {
  int64_t job_id = 0;
  if (!AuthoriseJob(app, req, &job_id, res)) return;
  const std::string& name = req.path_params.at(1);
  if (!UploadName(name))
    return (void)RefuseField(res, "name", "must be 1 to 64 of A-Z a-z 0-9 . _ - (no ..)");
  int64_t offset = 0;
  if (!req.HasQuery("offset")) return (void)RefuseField(res, "offset", "is required");
  if (!QueryInt(req, "offset", 0, int64_t{1} << 40, 0, &offset, res)) return;
  int64_t held = 0;
  engine::StatusOr<int64_t> size = app->AppendUpload(job_id, name, offset, req.body, &held);
  if (!size.ok()) {
    WriteStatus(res, size.status());
    if (size.status().code() == engine::StatusCode::kFailedPrecondition) {
      // The size the server holds, so an upload resumes where it really ended.
      json body = json::parse(res->body, nullptr, false);
      body["size"] = held;
      res->body = body.dump();
    }
    return;
  }
  Ok(res, {{"size", *size}});
}

// GET /api/v1/jobs/{id}/inputs/{name}
void InputRoute(ServerApp* app, const HttpRequest& req, HttpResponse* res) {
  int64_t job_id = 0;
  if (!AuthoriseJob(app, req, &job_id, res)) return;
  const std::string& name = req.path_params.at(1);
  if (!UploadName(name)) return (void)RefuseField(res, "name", "is not an input name");
  engine::StatusOr<std::string> path = app->JobInputPath(job_id, name);
  if (!path.ok()) return WriteStatus(res, path.status());
  engine::StatusOr<std::vector<uint8_t>> bytes = engine::ReadFileBytes(*path);
  if (!bytes.ok()) return WriteStatus(res, bytes.status());
  res->status = 200;
  res->content_type = "application/octet-stream";
  res->body.assign(bytes->begin(), bytes->end());
  res->headers["X-Content-SHA256"] = Sha256Hex(res->body);
}

}  // namespace

std::vector<Route> RemoteJobRoutes(ServerApp* app) {
  RouteList list;
  list.AddForJobs("POST", "/api/v1/jobs/{id}/lines",
                  "A remote job's numbered batch of event lines (and its end)",
                  [app](const HttpRequest& req, HttpResponse* res) { LinesRoute(app, req, res); });
  list.AddForJobs("PUT", "/api/v1/jobs/{id}/uploads/{name}",
                  "A chunk of a file a remote job uploads (checkpoint, model)",
                  [app](const HttpRequest& req, HttpResponse* res) { UploadRoute(app, req, res); });
  list.AddForJobs("GET", "/api/v1/jobs/{id}/inputs/{name}",
                  "A file the server prepared for a remote job (a model, a checkpoint)",
                  [app](const HttpRequest& req, HttpResponse* res) { InputRoute(app, req, res); });
  return list.Take();
}

}  // namespace server
