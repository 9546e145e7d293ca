// JSON shapes the CLI prints and the server stores: one place, so `artiqn train --events`,
// `artiqn eval --json` and the server's event stream agree field for field.
#pragma once

#include <nlohmann/json.hpp>

#include "engine/rl/evaluator.h"
#include "engine/rl/pilot.h"
#include "engine/rl/trainer.h"

namespace json_out {

// {"type": "episode", "episode", "frames", "return", "outcome", "steps", "alpha", "epsilon",
//  "loss", "stage", "success_rate", "frames_per_s", "elapsed_s", "eta_s", "start_level" (null
//  without the far-start curriculum)}
nlohmann::json TrainEventJson(const engine::TrainEvent& e);
// {"type": "heldout", "frames", "episode", "agent", "seconds", "rows": [EvalRowJson per n_obs],
//  and per n_obs N: "success_nN", "collision_nN", "timeout_nN"}
nlohmann::json HeldoutEventJson(const engine::HeldoutEvent& e);
// {"agent", "n_obs", "episodes", "return_mean", "return_sd", "success_rate", "collision_rate",
//  "timeout_rate", "success_ci", "collision_ci", "timeout_ci", "nav_time_s" (null if none),
//  "nav_time_sd", "successes", "detours", "detour_share" (null if no success),
//  "unseen_collisions" (collisions with what the ray along the move did not show), "line_blocked"
//  and "line_free": {"episodes", "successes", "collisions", "timeouts", "*_rate" (null when
//  empty), "*_ci"}}
nlohmann::json EvalRowJson(const engine::EvalRow& row);
// {"agent", "n_obs", "episode", "return", "outcome", "steps", "nav_time_s", "mean_alpha",
// "mean_rtv", "line_blocked", "unseen_collision", "max_deviation_m"}
nlohmann::json EpisodeJson(const engine::EpisodeRecord& e, const std::string& agent);
// {"action", "velocity": [vx, vy], "alpha", "next_alpha", "rtv", "q": [..], "taus": [..],
//  "quantiles": [[..] per action]}
nlohmann::json DecisionJson(const engine::Decision& d);
// A float as JSON; NaN and infinities become null (JSON has no NaN).
nlohmann::json Num(double value);

}  // namespace json_out
