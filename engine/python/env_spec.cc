#include "env_spec.h"

#include <nlohmann/json.hpp>

#include "engine/rl/config_json.h"

namespace artiqn_py {

using engine::Status;

engine::StatusOr<EnvSpec> MakeEnvSpec(const std::string& preset, const std::string& scenario,
                                      int n_obs, const std::string& map_json,
                                      const std::string& config_json) {
  EnvSpec spec;
  spec.preset = preset;
  spec.scenario_name = scenario;
  // The training config's reader knows the presets and names every bad env field ("env.dt_s").
  nlohmann::json doc = {{"preset", preset}};
  if (!config_json.empty()) {
    nlohmann::json env = nlohmann::json::parse(config_json, nullptr, false);
    if (env.is_discarded() || !env.is_object())
      return Status::InvalidArgument("config", "must be a dict of environment settings");
    doc["env"] = env;
  }
  engine::StatusOr<engine::TrainConfig> train = engine::TrainConfigFromJson(doc.dump());
  if (!train.ok()) {
    const std::string field = train.status().field();
    return Status::InvalidArgument(
        field.rfind("env.", 0) == 0 ? "config." + field.substr(4) : field,
        train.status().message());
  }
  spec.config = train->env;

  engine::ScenarioSpec& s = spec.scenario;
  if (n_obs >= 0 && scenario != "eval")
    return Status::InvalidArgument("n_obs", "is only for scenario \"eval\"");
  if (!map_json.empty() && scenario != "map")
    return Status::InvalidArgument("map", "is only for scenario \"map\"");
  if (scenario == "train") {
    s.kind = engine::ScenarioKind::kTraining;
  } else if (scenario == "eval") {
    s.kind = engine::ScenarioKind::kEval;
    s.n_obs = n_obs >= 0 ? n_obs : 6;
    if (s.n_obs > 64) return Status::InvalidArgument("n_obs", "must be in [0, 64]");
  } else if (scenario == "representative") {
    s.kind = engine::ScenarioKind::kRepresentative;
  } else if (scenario == "ushape") {
    s.kind = engine::ScenarioKind::kUShape;
  } else if (scenario == "room1" || scenario == "room2" || scenario == "room3") {
    s.kind = engine::ScenarioKind::kRoom;
    s.room = scenario.back() - '0';
  } else if (scenario == "map") {
    if (map_json.empty()) return Status::InvalidArgument("map", "scenario \"map\" needs a map");
    engine::StatusOr<engine::World> world = engine::ParseMapJson(map_json);
    if (!world.ok())
      return Status::InvalidArgument("map." + world.status().field(), world.status().message());
    s.kind = engine::ScenarioKind::kMap;
    s.map_json = map_json;
  } else {
    return Status::InvalidArgument("scenario",
                                   "must be train, eval, representative, ushape, room1, room2, "
                                   "room3 or map, got \"" +
                                       scenario + "\"");
  }
  return spec;
}

}  // namespace artiqn_py
