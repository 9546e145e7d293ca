// NavEnv: the paper's 2D nano-drone navigation task (Section III-C). A point mass at position p
// takes one of 12 velocity actions per control period T; it observes
// o = [px, py, d_g, r(+x), r(+y), r(-x), r(-y)] (4 noisy lasers, clipped to their range) and
// earns the paper's reward. All randomness comes from the env's own Rng.
// Not thread-safe; one NavEnv per thread. Step() does not allocate.
#pragma once

#include <array>

#include "engine/env/actions.h"
#include "engine/env/env_config.h"
#include "engine/env/scenario.h"
#include "engine/env/world.h"
#include "engine/rng.h"

namespace engine {

inline constexpr int kObsDim = 7;
using Observation = std::array<float, kObsDim>;

enum class Outcome {
  kRunning = 0,
  kGoal = 1,       // d_g < d_f
  kCollision = 2,  // the drone disc touched an obstacle or a wall
  kTimeout = 3,    // H steps without reaching the goal
};
const char* OutcomeName(Outcome outcome);

struct StepResult {
  Observation obs;
  float reward = 0.0f;
  Outcome outcome = Outcome::kRunning;
  bool done() const { return outcome != Outcome::kRunning; }
  float clearance_m = 0.0f;  // d_o: distance from the drone centre to the closest segment
};

class NavEnv {
 public:
  NavEnv(const EnvConfig& config, uint64_t seed);

  // New episode in a world made by `spec`. Returns the first observation.
  StatusOr<Observation> Reset(const ScenarioSpec& spec);
  // New episode in a given world (maps, replays, tests).
  Observation ResetToWorld(const World& world);
  // REQUIRES: a reset episode that is not done; 0 <= action < kNumActions.
  StepResult Step(int action);

  const World& world() const { return world_; }
  const EnvConfig& config() const { return config_; }
  Vec2 position() const { return position_; }
  int steps() const { return steps_; }
  float elapsed_s() const { return static_cast<float>(steps_) * config_.dt_s; }
  std::array<float, 4> last_lasers() const;
  Observation Observe();  // draws fresh laser noise

  const RngState& rng_state() const { return rng_.state(); }
  void set_rng_state(const RngState& state) { rng_.set_state(state); }

  // The reward of a step that ends with `outcome` at clearance d_o = `clearance_m` (exposed for
  // tests). Collision and goal are exclusive outcomes; see the .cc for the order of the cases.
  static float Reward(const EnvConfig& config, Outcome outcome, float clearance_m);

 private:
  Observation BeginEpisode();  // drone to world_.start, clock to 0, first observation

  EnvConfig config_;
  Rng rng_;
  World world_;
  Vec2 position_;
  int steps_ = 0;
  bool done_ = true;
  Observation last_obs_{};
  StepResult last_result_{};                         // returned again by a Step after done
  std::array<Vec2, kNumActions> action_velocity_{};  // ActionVelocity, computed once
};

}  // namespace engine
