#include "server/api/scenario_routes.h"

#include <algorithm>
#include <string>

#include "engine/env/scenario.h"
#include "lab/flight/flight_config.h"
#include "server/app/server_app.h"

namespace server {
namespace {

using engine::Status;
using nlohmann::json;

// A map a person saves must parse and be flyable; errors are named under "map.".
engine::StatusOr<std::string> ValidatedMap(const json& map) {
  if (!map.is_object()) return Status::InvalidArgument("map", "must be a map object");
  const std::string text = map.dump();
  engine::StatusOr<engine::World> world = engine::ParseMapJson(text);
  Status s = world.ok() ? engine::CheckMapFlyable(*world, engine::EnvConfig{}) : world.status();
  if (!s.ok()) {
    const std::string inner = s.field();
    return Status::InvalidArgument(inner.empty() || inner == "map_json" ? "map" : "map." + inner,
                                   s.message());
  }
  return text;
}

json ScenarioJson(const ScenarioRecord& r) {
  json map = json::parse(r.map_json, nullptr, false);
  const size_t obstacles =
      map.is_object() && map.contains("obstacles") && map["obstacles"].is_array()
          ? map["obstacles"].size()
          : 0;
  return {{"id", r.id},
          {"name", r.name},
          {"map", map},
          {"obstacles", obstacles},
          {"created_at", r.created_at},
          {"updated_at", r.updated_at}};
}

// 409 for a taken name names the field, so the form can show it there.
void WriteStoreStatus(HttpResponse* res, const Status& s) {
  if (s.code() == engine::StatusCode::kFailedPrecondition)
    return WriteError(res, 409, "conflict", s.message(), "name");
  WriteStatus(res, s);
}

bool ParseBody(const HttpRequest& req, json* body, HttpResponse* res) {
  *body = json::parse(req.body, nullptr, false);
  if (body->is_discarded() || !body->is_object()) {
    WriteError(res, 400, "invalid_argument", "body must be a JSON object", "body");
    return false;
  }
  for (const auto& [key, v] : body->items()) {
    if (key != "name" && key != "map") {
      WriteError(res, 400, "invalid_argument", "unknown field", key);
      return false;
    }
    if (key == "name" && !v.is_string()) {
      WriteError(res, 400, "invalid_argument", "must be a string", "name");
      return false;
    }
  }
  return true;
}

}  // namespace

Status ResolveScenarioName(ScenarioStore* scenarios, json* body) {
  if (!body->is_object() || !body->contains("config") || !(*body)["config"].is_object() ||
      !body->contains("kind") || !(*body)["kind"].is_string())
    return Status::Ok();
  const std::string kind = (*body)["kind"];
  json& config = (*body)["config"];
  if ((kind != "flight" && kind != "eval") || !config.contains("scenario") ||
      !config["scenario"].is_string())
    return Status::Ok();
  const std::string name = config["scenario"];
  if (kind == "flight" && flight::IsFlightScenarioName(name)) return Status::Ok();
  if (config.contains("map"))
    return Status::InvalidArgument("config.map", "give a scenario name or a map, not both");
  std::string map_text;
  engine::StatusOr<engine::World> fixed = engine::NamedFixedWorld(name, engine::EnvConfig{});
  if (kind == "eval" && fixed.ok()) {
    map_text = engine::WorldToJson(*fixed);
  } else {
    engine::StatusOr<ScenarioRecord> saved = scenarios->Get(name);
    if (saved.status().code() == engine::StatusCode::kNotFound) {
      std::string builtins;
      for (const std::string& n :
           kind == "eval" ? engine::FixedWorldNames() : flight::FlightScenarioNames())
        if (n != "map") builtins += (builtins.empty() ? "" : ", ") + n;
      return Status::InvalidArgument("config.scenario",
                                     "no scenario named \"" + name + "\" (built-in: " + builtins +
                                         "; or save it in the scenario library first)");
    }
    if (!saved.ok()) return saved.status();
    map_text = saved->map_json;
  }
  config["map"] = json::parse(map_text);
  if (kind == "flight") {
    config["scenario"] = "map";
    config["scenario_name"] = name;
  }
  return Status::Ok();
}

std::vector<Route> ScenarioRoutes(ServerApp* app) {
  ScenarioStore* scenarios = app->scenarios();
  std::vector<Route> routes;
  auto add = [&](const char* method, const char* pattern, bool mutating, const char* summary,
                 HttpHandler h) {
    routes.push_back({method, pattern, std::move(h), mutating, summary});
  };
  add("GET", "/api/v1/scenarios", false, "The scenario library, by name",
      [scenarios](const HttpRequest&, HttpResponse* res) {
        auto list = scenarios->List();
        if (!list.ok()) return WriteStatus(res, list.status());
        json out = json::array();
        for (const ScenarioRecord& r : *list) out.push_back(ScenarioJson(r));
        WriteJson(res, 200, json{{"scenarios", out}}.dump());
      });
  add("POST", "/api/v1/scenarios", true, "Save a map into the library (validated by the engine)",
      [scenarios](const HttpRequest& req, HttpResponse* res) {
        json body;
        if (!ParseBody(req, &body, res)) return;
        if (!body.contains("name"))
          return WriteError(res, 400, "invalid_argument", "is required", "name");
        if (!body.contains("map"))
          return WriteError(res, 400, "invalid_argument", "is required", "map");
        const std::string name = body["name"].get<std::string>();
        const Status name_ok = ValidateScenarioName(name, "name");
        if (!name_ok.ok()) return WriteStatus(res, name_ok);
        engine::StatusOr<std::string> map = ValidatedMap(body["map"]);
        if (!map.ok()) return WriteStatus(res, map.status());
        auto created = scenarios->Create(name, *map);
        if (!created.ok()) return WriteStoreStatus(res, created.status());
        WriteJson(res, 201, ScenarioJson(*created).dump());
      });
  add("POST", "/api/v1/scenarios/check", true,
      "Check a map as saving would, without saving it (for editors)",
      [](const HttpRequest& req, HttpResponse* res) {
        json body;
        if (!ParseBody(req, &body, res)) return;
        if (!body.contains("map"))
          return WriteError(res, 400, "invalid_argument", "is required", "map");
        engine::StatusOr<std::string> map = ValidatedMap(body["map"]);
        if (!map.ok()) return WriteStatus(res, map.status());
        WriteJson(res, 200,
                  json{{"flyable", true}, {"obstacles", body["map"]["obstacles"].size()}}.dump());
      });
  add("GET", "/api/v1/scenarios/{name}", false, "One saved scenario and its map",
      [scenarios](const HttpRequest& req, HttpResponse* res) {
        auto r = scenarios->Get(req.path_params[0]);
        if (!r.ok()) return WriteStatus(res, r.status());
        WriteJson(res, 200, ScenarioJson(*r).dump());
      });
  add("PATCH", "/api/v1/scenarios/{name}", true, "Rename a scenario and/or replace its map",
      [scenarios](const HttpRequest& req, HttpResponse* res) {
        json body;
        if (!ParseBody(req, &body, res)) return;
        std::optional<std::string> new_name, map;
        if (body.contains("name")) new_name = body["name"].get<std::string>();
        if (body.contains("map")) {
          engine::StatusOr<std::string> checked = ValidatedMap(body["map"]);
          if (!checked.ok()) return WriteStatus(res, checked.status());
          map = *checked;
        }
        if (!new_name && !map)
          return WriteError(res, 400, "invalid_argument", "give a new name and/or a map", "body");
        auto updated = scenarios->Update(req.path_params[0], new_name, map);
        if (!updated.ok()) return WriteStoreStatus(res, updated.status());
        WriteJson(res, 200, ScenarioJson(*updated).dump());
      });
  add("DELETE", "/api/v1/scenarios/{name}", true,
      "Delete a saved scenario (runs keep their copy of its map)",
      [scenarios](const HttpRequest& req, HttpResponse* res) {
        const Status s = scenarios->Delete(req.path_params[0]);
        if (!s.ok()) return WriteStatus(res, s);
        WriteJson(res, 200, json{{"name", req.path_params[0]}, {"deleted", true}}.dump());
      });
  return routes;
}

}  // namespace server
