#include "server/api/job_spec.h"

#include <cmath>
#include <regex>

#include "engine/env/scenario.h"
#include "engine/rl/config_json.h"
#include "engine/rl/evaluator.h"
#include "lab/flight/flight_config.h"

namespace server {
namespace {

using engine::Status;
using nlohmann::json;

Status Bad(const std::string& field, const std::string& message) {
  return Status::InvalidArgument(field, message);
}

engine::StatusOr<ModelRef> ParseModelRef(const json& v, const std::string& field) {
  ModelRef ref;
  if (v.is_number_integer()) {
    if (v.get<int64_t>() <= 0) return Bad(field, "must be a positive run id");
    ref.run_id = v.get<int64_t>();
    return ref;
  }
  if (v.is_string()) {
    // Only plain file names inside models/: no traversal, no absolute paths.
    static const std::regex kModelFile(R"(^models/[A-Za-z0-9][A-Za-z0-9._-]{0,120}\.model$)");
    const std::string s = v.get<std::string>();
    if (!std::regex_match(s, kModelFile) || s.find("..") != std::string::npos)
      return Bad(field, "must be a run id or \"models/NAME.model\"");
    ref.file = s;
    return ref;
  }
  return Bad(field, "must be a run id (integer) or \"models/NAME.model\"");
}

// A map document (engine/env/scenario.h), its errors named under `field` ("config.map.start").
engine::StatusOr<engine::World> ParseMap(const json& v, const std::string& field) {
  if (!v.is_object()) return Bad(field, "must be a map object (start, goal, obstacles)");
  engine::StatusOr<engine::World> world = engine::ParseMapJson(v.dump());
  if (!world.ok()) {
    const std::string inner = world.status().field();
    return Bad(inner.empty() || inner == "map_json" ? field : field + "." + inner,
               world.status().message());
  }
  return world;
}

engine::StatusOr<int64_t> Integer(const json& v, const std::string& field, int64_t lo, int64_t hi) {
  if (!v.is_number_integer()) return Bad(field, "must be an integer");
  const int64_t x = v.get<int64_t>();
  if (x < lo || x > hi)
    return Bad(field, "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return x;
}

engine::StatusOr<json> ValidateEval(const json& config, JobRequest* out) {
  size_t map_obstacles = 0;  // of config.map, when given
  json norm = {{"suite", "table2"}, {"n_obs", {2, 6, 12}}, {"episodes", 100},
               {"seed", 2022},      {"preset", ""},        {"trace", true}};
  for (const auto& [key, v] : config.items()) {
    const std::string field = "config." + key;
    if (key == "iqn" || key == "dqn") {
      auto ref = ParseModelRef(v, field);
      if (!ref.ok()) return ref.status();
      (key == "iqn" ? out->iqn : out->dqn) = *ref;
      norm[key] = v;
    } else if (key == "suite") {
      if (!v.is_string() || v.get<std::string>() != "table2")
        return Bad(field, "must be \"table2\"");
    } else if (key == "n_obs") {
      if (!v.is_array() || v.empty() || v.size() > 8) return Bad(field, "must be 1 to 8 integers");
      for (size_t i = 0; i < v.size(); ++i) {
        auto n = Integer(v[i], field + "[" + std::to_string(i) + "]", 0, 64);
        if (!n.ok()) return n.status();
      }
      norm[key] = v;
    } else if (key == "episodes") {
      auto n = Integer(v, field, 1, 1000);
      if (!n.ok()) return n.status();
      norm[key] = *n;
    } else if (key == "seed") {
      auto n = Integer(v, field, 0, (int64_t{1} << 53));
      if (!n.ok()) return n.status();
      norm[key] = *n;
    } else if (key == "preset") {
      if (!v.is_string() || (v != "" && v != "paper" && v != "reference"))
        return Bad(field, "must be \"paper\" or \"reference\"");
      norm[key] = v;
    } else if (key == "eta") {
      if (!v.is_number() || !std::isfinite(v.get<double>()) || v.get<double>() < 0 ||
          v.get<double>() > 100)
        return Bad(field, "must be a number in [0, 100]");
      norm[key] = v;
    } else if (key == "trace" || key == "trace_quantiles") {
      if (!v.is_boolean()) return Bad(field, "must be true or false");
      norm[key] = v;
    } else if (key == "thresholds") {
      norm[key] = v;
    } else if (key == "map") {
      auto world = ParseMap(v, field);
      if (!world.ok()) return world.status();
      map_obstacles = world->obstacles.size();
      norm[key] = v;
    } else if (key == "scenario") {
      // The library name the map came from (the launch route fills in its map): a label only.
      if (!v.is_string() || v.get<std::string>().empty() || v.get<std::string>().size() > 64)
        return Bad(field, "must be a scenario name");
      norm[key] = v;
    } else {
      return Bad(field, "unknown field");
    }
  }
  if (norm.contains("scenario") && !norm.contains("map"))
    return Bad("config.scenario", "needs its map (POST /api/v1/jobs fills it in from the library)");
  if (norm.contains("map")) {
    // A fixed map is one row per agent, labelled with its obstacle count.
    if (config.contains("n_obs"))
      return Bad("config.n_obs", "is not used with a map: its rows carry the map's obstacle count");
    norm["n_obs"] = {map_obstacles};
  }
  if (out->iqn.empty() && out->dqn.empty())
    return Bad("config.iqn", "an evaluation needs an iqn and/or a dqn model");
  if (norm.value("trace_quantiles", false) &&
      norm["episodes"].get<int64_t>() * static_cast<int64_t>(norm["n_obs"].size()) > 60)
    return Bad("config.trace_quantiles",
               "is for small evaluations: at most 60 episodes per agent (episodes x n_obs)");
  if (norm.value("trace_quantiles", false) && !norm.value("trace", true))
    return Bad("config.trace_quantiles", "needs trace");
  auto thresholds = ParseThresholds(norm);
  if (!thresholds.ok()) return thresholds.status();
  // A rule must judge a row this evaluation will have: one on an agent or an n_obs it does not
  // fly could never pass or fail, and a gate on it would be silently meaningless.
  const std::vector<std::string> agents =
      engine::Table2AgentNames(!out->iqn.empty(), !out->dqn.empty());
  for (size_t i = 0; i < thresholds->size(); ++i) {
    const Threshold& t = (*thresholds)[i];
    const std::string base = "config.thresholds[" + std::to_string(i) + "]";
    bool known_agent = false;
    std::string names;
    for (const std::string& a : agents) {
      known_agent = known_agent || a == t.agent;
      names += (names.empty() ? "" : ", ") + a;
    }
    if (!known_agent)
      return Bad(base + ".agent",
                 "\"" + t.agent + "\" is not evaluated here (agents: " + names + ")");
    bool known_n_obs = false;
    std::string counts;
    for (const json& n : norm["n_obs"]) {
      known_n_obs = known_n_obs || n.get<int>() == t.n_obs;
      counts += (counts.empty() ? "" : ", ") + std::to_string(n.get<int>());
    }
    if (!known_n_obs)
      return Bad(base + ".n_obs",
                 std::to_string(t.n_obs) + " is not evaluated here (n_obs: " + counts + ")");
  }
  out->thresholds = *thresholds;
  return norm;
}

engine::StatusOr<json> ValidateFlight(const json& config, JobRequest* out) {
  if (!config.contains("model"))
    return Bad("config.model", "is required (a run id or models/FILE)");
  auto ref = ParseModelRef(config["model"], "config.model");
  if (!ref.ok()) return ref.status();
  out->model = *ref;
  json rest = config;
  rest.erase("model");
  if (rest.contains("scenario_name")) {
    // The library name the map came from (the launch route fills in its map): a label only.
    const json& v = rest["scenario_name"];
    if (!v.is_string() || v.get<std::string>().empty() || v.get<std::string>().size() > 64)
      return Bad("config.scenario_name", "must be a scenario name");
    rest.erase("scenario_name");
  }
  engine::StatusOr<flight::FlightJobConfig> parsed = flight::ParseFlightJobConfig(rest, "config.");
  if (!parsed.ok()) return parsed.status();
  return config;
}

}  // namespace

engine::StatusOr<std::vector<Threshold>> ParseThresholds(const json& config) {
  std::vector<Threshold> out;
  if (!config.contains("thresholds")) return out;
  const json& list = config["thresholds"];
  if (!list.is_array() || list.size() > 64)
    return Bad("config.thresholds", "must be a list of at most 64 rules");
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string base = "config.thresholds[" + std::to_string(i) + "]";
    const json& rule = list[i];
    if (!rule.is_object()) return Bad(base, "must be an object");
    Threshold t;
    bool has_bound = false;
    for (const auto& [key, v] : rule.items()) {
      const std::string field = base + "." + key;
      if (key == "agent") {
        if (!v.is_string() || v.get<std::string>().empty() || v.get<std::string>().size() > 32)
          return Bad(field, "must be an agent name such as \"ART-IQN\"");
        t.agent = v.get<std::string>();
      } else if (key == "n_obs") {
        auto n = Integer(v, field, 0, 64);
        if (!n.ok()) return n.status();
        t.n_obs = static_cast<int>(*n);
      } else if (key == "metric") {
        if (!v.is_string() || (v != "success_rate" && v != "collision_rate" &&
                               v != "timeout_rate" && v != "return_mean"))
          return Bad(field, "must be success_rate, collision_rate, timeout_rate or return_mean");
        t.metric = v.get<std::string>();
      } else if (key == "min" || key == "max") {
        if (!v.is_number() || !std::isfinite(v.get<double>()))
          return Bad(field, "must be a finite number");
        if (has_bound) return Bad(field, "give either min or max, not both");
        has_bound = true;
        t.is_min = key == "min";
        t.value = v.get<double>();
      } else {
        return Bad(field, "unknown field");
      }
    }
    if (t.agent.empty()) return Bad(base + ".agent", "is required");
    if (t.metric.empty()) return Bad(base + ".metric", "is required");
    if (!rule.contains("n_obs")) return Bad(base + ".n_obs", "is required");
    if (!has_bound) return Bad(base + ".min", "min or max is required");
    out.push_back(t);
  }
  return out;
}

engine::StatusOr<JobRequest> ParseJobRequest(const std::string& body) {
  const json doc = json::parse(body, nullptr, /*allow_exceptions=*/false);
  if (doc.is_discarded()) return Bad("body", "is not valid JSON");
  if (!doc.is_object()) return Bad("body", "must be a JSON object");
  JobRequest req;
  json config = json::object();
  for (const auto& [key, v] : doc.items()) {
    if (key == "kind") {
      if (!v.is_string()) return Bad("kind", "must be \"train\", \"eval\" or \"flight\"");
      req.kind = v.get<std::string>();
      if (req.kind != "train" && req.kind != "eval" && req.kind != "flight")
        return Bad("kind", "must be \"train\", \"eval\" or \"flight\", got \"" + req.kind + "\"");
    } else if (key == "name") {
      if (!v.is_string()) return Bad("name", "must be a string");
      req.name = v.get<std::string>();
      if (req.name.size() > 200) return Bad("name", "must be at most 200 characters");
      for (unsigned char c : req.name)
        if (c < 0x20 || c == 0x7F) return Bad("name", "must not contain control characters");
    } else if (key == "config") {
      if (!v.is_object()) return Bad("config", "must be a JSON object");
      config = v;
    } else {
      return Bad(key, "unknown field");
    }
  }
  if (req.kind.empty()) return Bad("kind", "is required");
  if (req.kind == "train") {
    engine::StatusOr<engine::TrainConfig> tc = engine::TrainConfigFromJson(config.dump());
    if (!tc.ok()) {
      const Status& s = tc.status();
      return Bad("config." + s.field(), s.message());
    }
    if (tc->frames > 10000000) return Bad("config.frames", "must be <= 10000000");
    // Store what will run: the full config, preset resolved, defaults made explicit.
    req.config = json::parse(engine::TrainConfigToJson(*tc));
  } else if (req.kind == "eval") {
    engine::StatusOr<json> norm = ValidateEval(config, &req);
    if (!norm.ok()) return norm.status();
    req.config = *norm;
  } else {
    engine::StatusOr<json> norm = ValidateFlight(config, &req);
    if (!norm.ok()) return norm.status();
    req.config = *norm;
  }
  return req;
}

json EvalWorkerConfig(const JobRequest& request, const std::string& iqn_path,
                      const std::string& dqn_path) {
  json c = {{"n_obs", request.config["n_obs"]},
            {"episodes", request.config["episodes"]},
            {"seed", request.config["seed"]},
            {"preset", request.config["preset"]},
            {"trace", request.config["trace"]}};
  if (request.config.contains("trace_quantiles")) {
    // Every step's return distribution: ~10x the trace; only for small evaluations.
    c["trace_quantiles"] = request.config["trace_quantiles"];
  }
  if (request.config.contains("eta")) c["eta"] = request.config["eta"];
  if (request.config.contains("map")) c["map"] = request.config["map"];
  if (!iqn_path.empty()) c["iqn_model"] = iqn_path;
  if (!dqn_path.empty()) c["dqn_model"] = dqn_path;
  return c;
}

json FlightWorkerConfig(const JobRequest& request, const std::string& model_path) {
  json c = request.config;
  c.erase("model");
  c.erase("scenario_name");
  c["model_path"] = model_path;
  return c;
}

}  // namespace server
