#include "engine/rl/eval_spec.h"

#include <nlohmann/json.hpp>

#include "engine/env/scenario.h"
#include "engine/json/field_table.h"
#include "engine/rl/risk.h"

namespace engine {
namespace {

using json_fields::Field;
using nlohmann::json;

Field<EvalSpec> NObsField() {
  Field<EvalSpec> f;
  f.name = "n_obs";
  f.schema = {{"type", "array"},
              {"minItems", 1},
              {"maxItems", kMaxObsCounts},
              {"items", {{"type", "integer"}, {"minimum", 0}, {"maximum", kMaxObstacleCount}}}};
  f.read = [](const json& v, EvalSpec* s, const std::string& path) -> Status {
    if (!v.is_array() || v.empty() || v.size() > static_cast<size_t>(kMaxObsCounts))
      return Status::InvalidArgument(path,
                                     "must be 1 to " + std::to_string(kMaxObsCounts) + " integers");
    std::vector<int> counts;
    for (size_t i = 0; i < v.size(); ++i) {
      const json& n = v[i];
      if (!n.is_number_integer() || n.get<int64_t>() < 0 || n.get<int64_t>() > kMaxObstacleCount)
        return Status::InvalidArgument(
            path + "[" + std::to_string(i) + "]",
            "must be an integer in [0, " + std::to_string(kMaxObstacleCount) + "]");
      counts.push_back(n.get<int>());
    }
    s->n_obs = counts;
    return Status::Ok();
  };
  f.write = [](const EvalSpec& s, json* out) { (*out)["n_obs"] = s.n_obs; };
  return f;
}

Field<EvalSpec> MapField() {
  Field<EvalSpec> f;
  f.name = "map";
  f.schema = {{"type", "object"},
              {"description",
               "the engine's map JSON (start, goal, obstacles); every episode "
               "flies it, one row per agent at its obstacle count"}};
  f.read = [](const json& v, EvalSpec* s, const std::string& path) -> Status {
    if (!v.is_object()) return Status::InvalidArgument(path, "must be a map object");
    StatusOr<World> world = ParseMapJson(v.dump());
    if (!world.ok()) {
      const std::string inner = world.status().field();
      return Status::InvalidArgument(
          inner.empty() || inner == "map_json" ? path : path + "." + inner,
          world.status().message());
    }
    s->map_json = v.dump();
    return Status::Ok();
  };
  f.write = [](const EvalSpec& s, json* out) {
    if (!s.map_json.empty()) (*out)["map"] = json::parse(s.map_json);
  };
  return f;
}

Field<EvalSpec> TraceQuantilesField() {
  Field<EvalSpec> f = json_fields::Bool("trace_quantiles", &EvalSpec::trace_quantiles);
  f.schema["description"] = "every step's return distribution in the trajectories; needs trace";
  f.schema["x-max-episodes"] = kMaxTraceQuantileEpisodes;  // episodes x n_obs, per agent
  return f;
}

const std::vector<Field<EvalSpec>>& EvalSpecFields() {
  static const std::vector<Field<EvalSpec>> kFields = {
      NObsField(),
      json_fields::Number("episodes", &EvalSpec::episodes, 1, kMaxEvalEpisodes),
      json_fields::Number("seed", &EvalSpec::seed, 0, static_cast<double>(kMaxJsonSeed)),
      json_fields::Enum("preset", &EvalSpec::preset,
                        {{"", ""}, {"paper", "paper"}, {"reference", "reference"}}),
      json_fields::Number("eta", &EvalSpec::eta, 0, kEwafEtaMax, /*lo_open=*/true,
                          [](const EvalSpec& s) { return s.eta >= 0.0f; }),
      json_fields::Number("threads", &EvalSpec::threads, 1, 64),
      json_fields::Bool("trace", &EvalSpec::trace),
      TraceQuantilesField(),
      MapField(),
  };
  return kFields;
}

}  // namespace

Status EvalSpec::Validate() const { return json_fields::CheckFields(*this, EvalSpecFields(), ""); }

StatusOr<EvalSpec> EvalSpecFromJson(const std::string& json_text, const std::string& prefix) {
  const json doc = json::parse(json_text, nullptr, /*allow_exceptions=*/false);
  if (doc.is_discarded() || !doc.is_object())
    return Status::InvalidArgument(prefix.empty() ? "config" : prefix.substr(0, prefix.size() - 1),
                                   "must be a JSON object");
  EvalSpec spec;
  ENGINE_RETURN_IF_ERROR(json_fields::ApplyFields(doc, EvalSpecFields(), prefix, &spec));
  return spec;
}

std::string EvalSpecToJson(const EvalSpec& spec) {
  return json_fields::WriteFields(spec, EvalSpecFields()).dump();
}

std::string EvalSpecJsonSchema() { return json_fields::ObjectSchema(EvalSpecFields()).dump(); }

}  // namespace engine
