// What an evaluation asks for before any model is loaded, with its one JSON reader and its
// limits: `artiqn eval`'s flags, the API's eval jobs and the `run-job` child all read it here.
// {"n_obs": [ints], "episodes", "seed", "preset": "" | "paper" | "reference", "eta" (ART-IQN's
//  EWAF step size; absent = the model's), "threads", "trace", "trace_quantiles", "map": {...}}
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "engine/rl/evaluator.h"
#include "engine/status.h"

namespace engine {

inline constexpr int kMaxObstacleCount = 64;  // an n_obs, in every suite
inline constexpr int kMaxObsCounts = 8;       // n_obs values in one evaluation
inline constexpr int kMaxEvalEpisodes = 100000;
inline constexpr uint64_t kMaxJsonSeed = uint64_t{1} << 53;  // exact in every JSON reader
// Every step's return distribution is ~10x the trace: at most this many episodes per agent
// (episodes x n_obs) keep it.
inline constexpr int kMaxTraceQuantileEpisodes = 60;

struct EvalSpec {
  std::vector<int> n_obs = {2, 6, 12};
  int episodes = 100;  // per agent and n_obs
  uint64_t seed = kTable2SuiteSeed;
  std::string preset;  // "": the environment the model was trained in
  float eta = -1.0f;   // < 0: the model's own
  int threads = 2;
  bool trace = true;
  bool trace_quantiles = false;  // every step's return distribution: small evaluations only
  std::string map_json;          // a fixed map for every episode, when not empty
  // InvalidArgument naming the field ("n_obs[1]", "eta"), with the same limits as the reader.
  Status Validate() const;
};

// Field names in errors start with `prefix` ("config.").
StatusOr<EvalSpec> EvalSpecFromJson(const std::string& json_text, const std::string& prefix = "");
std::string EvalSpecToJson(const EvalSpec& spec);
// JSON Schema (OpenAPI 3.0) of EvalSpecFromJson's input, from the reader's own field table.
std::string EvalSpecJsonSchema();

}  // namespace engine
