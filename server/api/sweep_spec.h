// Sweeps: one job per point of a grid over a base config. PlanSweep reads a POST /api/v1/sweeps
// body, {"kind": "train" | "eval", "name", "base": {config}, "grid": {"seed": [1, 2, 3],
// "env.safety_margin_m": [true, false]}, "executor": "local" | "slurm", "resources": {...}}, and
// returns every point as the JobRequest a single job with that config would be, validated by the
// same reader (ParseJobRequest), before anything is queued. Errors name the field:
// "grid.env.safety_margin_m[1]" for a value the config refuses, "grid.nope" for a key no config
// has, "base.frames" for the base.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/status.h"
#include "server/api/job_spec.h"

namespace server {

// At most this many points per sweep, whatever the server allows (SweepLimits below it).
inline constexpr size_t kMaxSweepPoints = 1000;
inline constexpr size_t kMaxSweepNameChars = 120;

struct SweepPoint {
  nlohmann::json
      values;  // this point's grid values by key, e.g. {"seed": 2, "env.safety_margin_m": true}
  JobRequest request;  // name "<sweep name> seed=2 env.safety_margin_m=true"
};

struct SweepPlan {
  std::string kind;  // train | eval
  std::string name;
  std::string executor;      // local | slurm
  nlohmann::json resources;  // slurm only, as a job's "resources"
  nlohmann::json base, grid;
  std::vector<SweepPoint> points;  // the grid's product, its first key varying slowest
};

// max_points: the server's limit, in [1, kMaxSweepPoints].
engine::StatusOr<SweepPlan> PlanSweep(const std::string& body, size_t max_points);

// A single job's refusal of `job_field` ("config.seed") in a sweep's words, for the point with
// these grid values: "grid.seed[1]" when the grid sets that key (just "grid.KEY" for an unknown
// field), else "base.seed". Each axis holds no value twice, so the value finds its index.
std::string SweepField(const std::string& job_field, const std::string& message,
                       const nlohmann::json& grid, const nlohmann::json& values);

// `config` with the value at a dotted key ("env.safety_margin_m") set; InvalidArgument naming
// grid.<key> when a step of the path is not an object in the base.
engine::Status SetAtPath(const std::string& key, const nlohmann::json& value,
                         nlohmann::json* config);

}  // namespace server
