// The flight job's configuration: one strict JSON parser shared by the API (which validates a
// launch before anything is stored) and the `run-job` child (which flies it). Keys:
//   "drone": "sim" | "udp://HOST:PORT" | "radio://N/CH/RATE/ADDR"   (default "sim")
//   "scenario": "representative" | "ushape" | "training" | "room1" | "room2" | "room3" | "map"
//   "map": {map JSON}  (scenario "map"; engine/env/scenario.h),  "seed": int (training worlds)
//   "art": bool (default true), "alpha": (0, 1] (the fixed alpha when art is false),
//   "eta": [0, 100] (EWAF step size; default the model's), "height_m": [0.2, 2],
//   "max_steps": [1, 100000], "lease_s": 0 or [0.2, 60] (keepalive lease of the controlling
//   client; 0 = none), "time_scale": [0.1, 20] (sim only), "require_decks": bool,
//   "sim": {"latency_s", "tau_s", "range_noise_sd_m", "range_dropout", "position_noise_sd_m",
//           "battery_v"}
// The model is not parsed here: the API reads "model" (a run id or models/FILE), the job reads
// "model_path"; each caller removes its key first.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/env/world.h"
#include "engine/status.h"
#include "hw/sim_drone.h"
#include "lab/flight/flight_session.h"

namespace flight {

// The smallest fixed CVaR alpha a flight takes (at launch and by set_alpha); eta's limits are
// EWAF's (engine::kEwafEtaMax).
inline constexpr float kMinFlightAlpha = 0.01f;

struct FlightJobConfig {
  std::string drone = "sim";
  std::string scenario = "representative";
  std::string map_json;  // scenario "map"
  uint64_t seed = 1;
  bool art = true;
  float alpha = 1.0f;
  float eta = -1.0f;  // < 0: the model's default
  FlightConfig session;
  hw::SimDroneConfig sim;
};

// Field names in errors are prefixed with `prefix` (e.g. "config.").
engine::StatusOr<FlightJobConfig> ParseFlightJobConfig(const nlohmann::json& config,
                                                       const std::string& prefix);

// JSON Schema (OpenAPI 3.0) of ParseFlightJobConfig's input, from the parser's own field table.
nlohmann::json FlightJobConfigSchema();

// The scenario names a flight config takes (the built-in worlds, "training", "map").
const std::vector<std::string>& FlightScenarioNames();
bool IsFlightScenarioName(const std::string& name);

// The world a scenario flies in (training worlds drawn from `seed`).
engine::StatusOr<engine::World> FlightWorld(const FlightJobConfig& config);

}  // namespace flight
