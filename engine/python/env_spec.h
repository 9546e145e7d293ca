// What a Python environment is made of: the preset's EnvConfig with the caller's overrides, and
// the scenario that makes each episode's world. Shared by the single and vector environments.
#pragma once

#include <string>

#include "engine/env/env_config.h"
#include "engine/env/scenario.h"
#include "engine/status.h"

namespace artiqn_py {

struct EnvSpec {
  engine::EnvConfig config;
  engine::ScenarioSpec scenario;  // stage is set at each reset for "train"
  std::string preset;
  std::string scenario_name;
};

// preset: "paper" | "reference" | "lab"; scenario: "train" (curriculum stage 1 or 2, chosen at
// reset), "eval" (the fixed start, n_obs obstacles, default 6), "representative", "ushape",
// "room1".."room3", or "map" with map_json; n_obs < 0: not given (only "eval" takes it);
// config_json: "" or a JSON object of EnvConfig fields applied over the preset.
// InvalidArgument naming the argument otherwise.
engine::StatusOr<EnvSpec> MakeEnvSpec(const std::string& preset, const std::string& scenario,
                                      int n_obs, const std::string& map_json,
                                      const std::string& config_json);

}  // namespace artiqn_py
