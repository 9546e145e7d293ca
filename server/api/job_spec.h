// Strict validation of POST /api/v1/jobs bodies: {"kind", "name", "config", "executor",
// "resources"}. The config takes
// the same keys as the CLI flags of `artiqn train` / `artiqn eval`. Any unknown field, wrong type
// or out-of-range value is InvalidArgument naming the field ("config.n_obs[1]").
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/status.h"

namespace server {

// The limits of a job request beyond the engine's configs, published in openapi.json.
inline constexpr size_t kMaxJobNameChars = 200;
inline constexpr size_t kMaxAgentNameChars = 32;
inline constexpr size_t kMaxThresholds = 64;
inline constexpr size_t kMaxScenarioLabelChars = 64;
// A model file the API may name: a plain file inside models/ (no traversal, no absolute path).
inline constexpr const char* kModelFilePattern =
    R"(^models/[A-Za-z0-9][A-Za-z0-9._-]{0,120}\.model$)";
inline constexpr const char* kThresholdMetrics[] = {"success_rate", "collision_rate",
                                                    "timeout_rate", "return_mean"};

// One pass/fail rule of an evaluation report, judged on the confidence bound that makes it hard
// to pass by luck: a "min" on the lower bound of the 95% interval, a "max" on the upper bound.
struct Threshold {
  std::string agent;  // e.g. "ART-IQN"
  int n_obs = 0;
  std::string metric;  // success_rate | collision_rate | timeout_rate | return_mean
  bool is_min = true;
  double value = 0.0;
};

// A model named by a stored training run or by a file under models/.
struct ModelRef {
  int64_t run_id = 0;  // > 0 when named by run
  std::string file;    // "models/NAME.model" otherwise
  bool empty() const { return run_id == 0 && file.empty(); }
};

struct JobRequest {
  std::string kind;  // train | eval | flight
  std::string name;
  nlohmann::json config;  // normalised (validated) config, stored with the run
  // eval only:
  ModelRef iqn, dqn;
  // flight only:
  ModelRef model;
  std::vector<Threshold> thresholds;
  std::string executor = "local";  // local | slurm (not for flights: the radio is here)
  nlohmann::json resources;        // slurm only: {"cpus", "mem_mb", ...} (ParseSlurmResources)
};

engine::StatusOr<JobRequest> ParseJobRequest(const std::string& body);
// "executor" and "resources" of a job or sweep body checked together (resources are Slurm's).
engine::Status CheckExecutor(const std::string& kind, const std::string& executor,
                             const nlohmann::json& resources);
// The eval config as the run-job worker reads it, with model paths filled in.
nlohmann::json EvalWorkerConfig(const JobRequest& request, const std::string& iqn_path,
                                const std::string& dqn_path);
// The flight config as the run-job worker reads it: "model" replaced by "model_path".
nlohmann::json FlightWorkerConfig(const JobRequest& request, const std::string& model_path);
engine::StatusOr<std::vector<Threshold>> ParseThresholds(const nlohmann::json& config);

// JSON Schema (OpenAPI 3.0) of each kind's config as ParseJobRequest reads it, from the same
// limits: {"TrainConfig", "EvalConfig", "FlightConfig", "RunStatus", "RunKind"}, for
// components.schemas of openapi.json.
nlohmann::json JobConfigSchemas();

}  // namespace server
