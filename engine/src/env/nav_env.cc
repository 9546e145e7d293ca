#include "engine/env/nav_env.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <utility>

#include "env/world_kernels.h"

namespace engine {
namespace {

// The paper's reward constants (Section III-A, reward function).
constexpr float kGoalReward = 50.0f;
constexpr float kCollisionReward = -25.0f;
constexpr float kNearGain = 5.0f;     // per metre inside the safety margin
constexpr float kStepReward = -0.1f;  // "otherwise"; the reference adds it to every case

float Distance(Vec2 a, Vec2 b) { return std::hypot(a.x - b.x, a.y - b.y); }

}  // namespace

const char* OutcomeName(Outcome outcome) {
  switch (outcome) {
    case Outcome::kRunning:
      return "running";
    case Outcome::kGoal:
      return "goal";
    case Outcome::kCollision:
      return "collision";
    case Outcome::kTimeout:
      return "timeout";
  }
  return "unknown";
}

NavEnv::NavEnv(const EnvConfig& config, uint64_t seed) : config_(config), rng_(seed) {
  for (int a = 0; a < kNumActions; ++a) action_velocity_[a] = ActionVelocity(a, config_.v_max_mps);
  // A Step before any Reset is a precondition violation; in release it reports a finished
  // episode so a caller's loop terminates.
  last_result_.outcome = Outcome::kTimeout;
}

StatusOr<Observation> NavEnv::Reset(const ScenarioSpec& spec) {
  StatusOr<World> world = MakeWorld(config_, spec, &rng_);
  if (!world.ok()) return world.status();
  world_ = std::move(world).value();
  return BeginEpisode();
}

Observation NavEnv::ResetToWorld(const World& world) {
  world_ = world;
  // The caller may have edited the obstacles without rebuilding; a stale table would silently
  // put the drone in a different world.
  world_.BuildSegments();
  return BeginEpisode();
}

Observation NavEnv::BeginEpisode() {
  position_ = world_.start;
  steps_ = 0;
  done_ = false;
  last_result_ = StepResult{};
  last_result_.obs = Observe();
  last_result_.clearance_m = ClearanceAt(world_, position_);
  return last_result_.obs;
}

std::array<float, 4> NavEnv::last_lasers() const {
  return {last_obs_[3], last_obs_[4], last_obs_[5], last_obs_[6]};
}

Observation NavEnv::Observe() {
  const std::array<float, 4> exact = CastLasers(world_, position_, config_.laser_range_m);
  last_obs_[0] = position_.x;
  last_obs_[1] = position_.y;
  last_obs_[2] = Distance(position_, world_.goal);
  for (int i = 0; i < 4; ++i) {
    const float noisy = exact[i] + config_.laser_noise_sd_m * static_cast<float>(rng_.Normal());
    last_obs_[3 + i] = std::clamp(noisy, 0.0f, config_.laser_range_m);
  }
  return last_obs_;
}

// Paper: collision, then goal, then the near band r_d < d_o < d_s, otherwise the step penalty; a
// timeout step earns the reward of its position. A drone touching a wall at the goal collided.
// Reference: timeout first (step penalty only), then collision, goal and the near band measured
// on the surface distance d_o - r_d, each with the step penalty added.
float NavEnv::Reward(const EnvConfig& config, Outcome outcome, float clearance_m) {
  const float r_d = config.drone_radius_m;
  const float d_s = config.safety_margin_m;
  if (config.reward_style == RewardStyle::kPaper) {
    if (outcome == Outcome::kCollision) return kCollisionReward;
    if (outcome == Outcome::kGoal) return kGoalReward;
    if (clearance_m > r_d && clearance_m < d_s) return kNearGain * (clearance_m - d_s);
    return kStepReward;
  }
  if (outcome == Outcome::kTimeout) return kStepReward;
  if (outcome == Outcome::kCollision) return kStepReward + kCollisionReward;
  if (outcome == Outcome::kGoal) return kStepReward + kGoalReward;
  const float surface_m = clearance_m - r_d;
  if (surface_m < d_s) return kStepReward - kNearGain * (d_s - surface_m);
  return kStepReward;
}

StepResult NavEnv::Step(int action) {
  assert(!done_ && "Step after the episode ended; call Reset");
  assert(action >= 0 && action < kNumActions);
  // Release builds treat both violations as a no-op that repeats the last result.
  if (done_ || action < 0 || action >= kNumActions) return last_result_;

  const Vec2 p0 = position_;
  const Vec2 v = action_velocity_[action];
  const Vec2 p1{p0.x + v.x * config_.dt_s, p0.y + v.y * config_.dt_s};
  const float r_d = config_.drone_radius_m;
  // The swept test sees the whole move, so a step longer than 2 r_d cannot jump a thin wall;
  // the reference only looks at where the drone lands.
  float clearance_m = 0.0f;
  bool collided = false;
  if (config_.swept_collision) {
    const MoveClearance c = SweptAndEndClearance(world_, p0, p1);
    clearance_m = c.end_m;
    collided = c.swept_m <= r_d;
  } else {
    clearance_m = ClearanceAt(world_, p1);
    collided = clearance_m <= r_d;
  }
  const bool at_goal = Distance(p1, world_.goal) < config_.goal_radius_m;
  position_ = p1;
  ++steps_;
  const bool out_of_time = steps_ >= config_.horizon_steps;

  Outcome outcome = Outcome::kRunning;
  if (config_.reward_style == RewardStyle::kReference && out_of_time) {
    outcome = Outcome::kTimeout;
  } else if (collided) {
    outcome = Outcome::kCollision;
  } else if (at_goal) {
    outcome = Outcome::kGoal;
  } else if (out_of_time) {
    outcome = Outcome::kTimeout;
  }

  StepResult result;
  result.obs = Observe();
  result.outcome = outcome;
  result.clearance_m = clearance_m;
  result.reward = Reward(config_, outcome, clearance_m);
  done_ = result.done();
  last_result_ = result;
  return result;
}

}  // namespace engine
