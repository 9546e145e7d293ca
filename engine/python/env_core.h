// EnvCore: one NavEnv behind the Python NavEnv, with Gymnasium's reset semantics (a seed
// reseeds the environment's own Rng; no seed continues its stream) and checked arguments.
// VectorEnvCore: N of them stepped together on raw arrays, with "next step" autoreset.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "engine/env/nav_env.h"
#include "env_spec.h"

namespace artiqn_py {

class EnvCore {
 public:
  EnvCore(EnvSpec spec, uint64_t seed);
  // The first observation of a new episode; stage 1 or 2 for "train" (ignored otherwise).
  // InvalidArgument for a bad stage or a world the scenario cannot make.
  engine::StatusOr<engine::Observation> Reset(std::optional<uint64_t> seed, int stage);
  // FailedPrecondition before a reset or after the episode ended; InvalidArgument for an action
  // outside [0, 12).
  engine::StatusOr<engine::StepResult> Step(int64_t action);

  const engine::NavEnv& env() const { return env_; }
  const EnvSpec& spec() const { return spec_; }
  bool running() const { return running_; }
  float clearance_m() const { return clearance_m_; }

 private:
  EnvSpec spec_;
  engine::NavEnv env_;
  bool running_ = false;
  float clearance_m_ = 0.0f;
};

class VectorEnvCore {
 public:
  // Environment i is seeded with seed + i, as Gymnasium's vector environments seed theirs.
  VectorEnvCore(EnvSpec spec, int num_envs, uint64_t seed, int threads);
  int num_envs() const { return static_cast<int>(envs_.size()); }
  // obs: num_envs x 7; seeds: null or num_envs of them.
  engine::Status Reset(const uint64_t* seeds, int stage, float* obs);
  // actions: num_envs; out: obs num_envs x 7, rewards, terminated, truncated, outcome codes
  // (engine::Outcome). An environment that ended on the previous call is reset instead of
  // stepped (its action is ignored): reward 0, not terminated, not truncated, outcome running.
  // Runs without Python: the caller releases the GIL.
  engine::Status Step(const int64_t* actions, float* obs, double* rewards, bool* terminated,
                      bool* truncated, int8_t* outcomes);

 private:
  void StepRange(int begin, int end, const int64_t* actions, float* obs, double* rewards,
                 bool* terminated, bool* truncated, int8_t* outcomes);
  std::vector<EnvCore> envs_;
  std::vector<uint8_t> ended_;  // 1: reset at the next step
  int stage_ = 1;
  int threads_ = 1;
};

}  // namespace artiqn_py
