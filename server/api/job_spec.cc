#include "server/api/job_spec.h"

#include <algorithm>
#include <cmath>
#include <regex>

#include "engine/env/scenario.h"
#include "engine/rl/config_json.h"
#include "engine/rl/eval_spec.h"
#include "engine/rl/evaluator.h"
#include "lab/flight/flight_config.h"
#include "server/jobs/job_protocol.h"
#include "server/jobs/slurm_protocol.h"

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
    static const std::regex kModelFile(kModelFilePattern);
    const std::string s = v.get<std::string>();
    if (!std::regex_match(s, kModelFile) || s.find("..") != std::string::npos)
      return Bad(field, "must be a run id or \"models/NAME.model\"");
    ref.file = s;
    return ref;
  }
  return Bad(field, "must be a run id (integer) or \"models/NAME.model\"");
}

engine::StatusOr<int64_t> Integer(const json& v, const std::string& field, int64_t lo, int64_t hi) {
  if (!v.is_number_integer()) return Bad(field, "must be an integer");
  const int64_t x = v.get<int64_t>();
  if (x < lo || x > hi)
    return Bad(field, "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return x;
}

// The keys of an eval job beyond the engine's EvalSpec: the models, the suite's name, the
// pass/fail rules and the library name of the map.
const char* const kEvalJobKeys[] = {"iqn", "dqn", "suite", "thresholds", "scenario"};

engine::StatusOr<json> ValidateEval(const json& config, JobRequest* out) {
  json suite = json::object();  // the engine's part, read by its one reader
  json norm = {{"suite", "table2"}};
  for (const auto& [key, v] : config.items()) {
    const std::string field = "config." + key;
    if (std::find(std::begin(kEvalJobKeys), std::end(kEvalJobKeys), key) ==
        std::end(kEvalJobKeys)) {
      suite[key] = v;
    } else if (key == "iqn" || key == "dqn") {
      auto ref = ParseModelRef(v, field);
      if (!ref.ok()) return ref.status();
      (key == "iqn" ? out->iqn : out->dqn) = *ref;
      norm[key] = v;
    } else if (key == "suite") {
      if (!v.is_string() || v.get<std::string>() != "table2")
        return Bad(field, "must be \"table2\"");
    } else if (key == "thresholds") {
      norm[key] = v;
    } else if (key == "scenario") {
      // The library name the map came from (the launch route fills in its map): a label only.
      if (!v.is_string() || v.get<std::string>().empty() ||
          v.get<std::string>().size() > kMaxScenarioLabelChars)
        return Bad(field, "must be a scenario name");
      norm[key] = v;
    }
  }
  engine::StatusOr<engine::EvalSpec> spec = engine::EvalSpecFromJson(suite.dump(), "config.");
  if (!spec.ok()) return spec.status();
  norm.update(json::parse(engine::EvalSpecToJson(*spec)));
  if (norm.contains("scenario") && !norm.contains("map"))
    return Bad("config.scenario", "needs its map (POST /api/v1/jobs fills it in from the library)");
  if (norm.contains("map")) {
    // A fixed map is one row per agent, labelled with its obstacle count.
    if (config.contains("n_obs"))
      return Bad("config.n_obs", "is not used with a map: its rows carry the map's obstacle count");
    // EvalSpec's reader has already checked the map against the engine's own reader.
    const json& obstacles = norm["map"].value("obstacles", json::array());
    norm["n_obs"] = {obstacles.is_array() ? obstacles.size() : 0};
  }
  if (out->iqn.empty() && out->dqn.empty())
    return Bad("config.iqn", "an evaluation needs an iqn and/or a dqn model");
  if (norm.value("trace_quantiles", false) &&
      norm["episodes"].get<int64_t>() * static_cast<int64_t>(norm["n_obs"].size()) >
          engine::kMaxTraceQuantileEpisodes)
    return Bad("config.trace_quantiles", "is for small evaluations: at most " +
                                             std::to_string(engine::kMaxTraceQuantileEpisodes) +
                                             " episodes per agent (episodes x n_obs)");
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
    if (!v.is_string() || v.get<std::string>().empty() ||
        v.get<std::string>().size() > kMaxScenarioLabelChars)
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
  if (!list.is_array() || list.size() > kMaxThresholds)
    return Bad("config.thresholds",
               "must be a list of at most " + std::to_string(kMaxThresholds) + " rules");
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string base = "config.thresholds[" + std::to_string(i) + "]";
    const json& rule = list[i];
    if (!rule.is_object()) return Bad(base, "must be an object");
    Threshold t;
    bool has_bound = false;
    for (const auto& [key, v] : rule.items()) {
      const std::string field = base + "." + key;
      if (key == "agent") {
        if (!v.is_string() || v.get<std::string>().empty() ||
            v.get<std::string>().size() > kMaxAgentNameChars)
          return Bad(field, "must be an agent name such as \"ART-IQN\"");
        t.agent = v.get<std::string>();
      } else if (key == "n_obs") {
        auto n = Integer(v, field, 0, engine::kMaxObstacleCount);
        if (!n.ok()) return n.status();
        t.n_obs = static_cast<int>(*n);
      } else if (key == "metric") {
        const auto& metrics = kThresholdMetrics;
        if (!v.is_string() || std::find(std::begin(metrics), std::end(metrics),
                                        v.get<std::string>()) == std::end(metrics))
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
      if (req.name.size() > kMaxJobNameChars)
        return Bad("name", "must be at most " + std::to_string(kMaxJobNameChars) + " characters");
      for (unsigned char c : req.name)
        if (c < 0x20 || c == 0x7F) return Bad("name", "must not contain control characters");
    } else if (key == "config") {
      if (!v.is_object()) return Bad("config", "must be a JSON object");
      config = v;
    } else if (key == "executor") {
      if (!v.is_string() || (v != "local" && v != "slurm"))
        return Bad("executor", "must be \"local\" or \"slurm\"");
      req.executor = v.get<std::string>();
    } else if (key == "resources") {
      req.resources = v;
    } else {
      return key.empty() ? Bad("body", "has an empty key") : Bad(key, "unknown field");
    }
  }
  if (req.kind.empty()) return Bad("kind", "is required");
  ENGINE_RETURN_IF_ERROR(CheckExecutor(req.kind, req.executor, req.resources));
  if (req.kind == "train") {
    engine::StatusOr<engine::TrainConfig> tc = engine::TrainConfigFromJson(config.dump());
    if (!tc.ok()) {
      const Status& s = tc.status();
      return Bad("config." + s.field(), s.message());
    }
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

Status CheckExecutor(const std::string& kind, const std::string& executor, const json& resources) {
  if (executor == "slurm" && kind == "flight")
    return Bad("executor", "flights run on the server that holds the radio, not on Slurm");
  if (resources.is_null()) return Status::Ok();
  if (executor != "slurm") return Bad("resources", "are Slurm's: set \"executor\": \"slurm\"");
  return ParseSlurmResources(resources.dump()).status();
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
  if (request.config.contains("threads")) c["threads"] = request.config["threads"];
  if (request.config.contains("map")) c["map"] = request.config["map"];
  if (!iqn_path.empty()) c["iqn_model"] = iqn_path;
  if (!dqn_path.empty()) c["dqn_model"] = dqn_path;
  return c;
}

json JobConfigSchemas() {
  const json model_ref = {
      {"oneOf",
       {{{"type", "integer"}, {"minimum", 1}, {"description", "a training run's id"}},
        {{"type", "string"}, {"pattern", kModelFilePattern}}}}};
  const json label = {{"type", "string"}, {"minLength", 1}, {"maxLength", kMaxScenarioLabelChars}};

  json eval = json::parse(engine::EvalSpecJsonSchema());
  eval["properties"]["threads"]["description"] = "worker threads of the evaluation";
  eval["properties"]["iqn"] = model_ref;
  eval["properties"]["dqn"] = model_ref;
  eval["properties"]["suite"] = {{"type", "string"}, {"enum", {"table2"}}};
  eval["properties"]["scenario"] = label;
  eval["properties"]["scenario"]["description"] =
      "a saved scenario or a fixed world (x-fixed-worlds); its map is copied in";
  eval["properties"]["scenario"]["x-fixed-worlds"] = engine::FixedWorldNames();
  json agents = json::array();
  for (const std::string& a : engine::Table2AgentNames(true, true)) agents.push_back(a);
  eval["properties"]["thresholds"] = {
      {"type", "array"},
      {"maxItems", kMaxThresholds},
      {"items",
       {{"type", "object"},
        {"additionalProperties", false},
        {"required", {"agent", "n_obs", "metric"}},
        {"properties",
         {{"agent", {{"type", "string"}, {"maxLength", kMaxAgentNameChars}, {"enum", agents}}},
          {"n_obs", {{"type", "integer"}, {"minimum", 0}, {"maximum", engine::kMaxObstacleCount}}},
          {"metric", {{"type", "string"}, {"enum", kThresholdMetrics}}},
          {"min", {{"type", "number"}}},
          {"max", {{"type", "number"}}}}}}}};

  json flight = flight::FlightJobConfigSchema();
  flight["properties"]["model"] = model_ref;
  flight["properties"]["scenario_name"] = label;
  flight["required"] = {"model"};

  json statuses = json::array(), terminal = json::array();
  for (job_protocol::JobStatus s : job_protocol::kAllJobStatuses) {
    statuses.push_back(job_protocol::JobStatusName(s));
    if (job_protocol::IsTerminal(s)) terminal.push_back(job_protocol::JobStatusName(s));
  }
  return {{"TrainConfig", json::parse(engine::TrainConfigJsonSchema())},
          {"EvalConfig", eval},
          {"FlightConfig", flight},
          {"RunStatus", {{"type", "string"}, {"enum", statuses}, {"x-terminal", terminal}}},
          {"RunKind", {{"type", "string"}, {"enum", job_protocol::kJobKinds}}}};
}

json FlightWorkerConfig(const JobRequest& request, const std::string& model_path) {
  json c = request.config;
  c.erase("model");
  c.erase("scenario_name");
  c["model_path"] = model_path;
  return c;
}

}  // namespace server
