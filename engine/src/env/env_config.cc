#include "engine/env/env_config.h"

#include <cmath>

namespace engine {
namespace {

Status RequirePositive(const char* field, float value) {
  if (!std::isfinite(value) || value <= 0.0f)
    return Status::InvalidArgument(field, "must be a finite number > 0");
  return Status::Ok();
}

}  // namespace

Status EnvConfig::Validate() const {
  ENGINE_RETURN_IF_ERROR(RequirePositive("arena_half_width_m", arena_half_width_m));
  ENGINE_RETURN_IF_ERROR(RequirePositive("dt_s", dt_s));
  ENGINE_RETURN_IF_ERROR(RequirePositive("goal_radius_m", goal_radius_m));
  ENGINE_RETURN_IF_ERROR(RequirePositive("drone_radius_m", drone_radius_m));
  ENGINE_RETURN_IF_ERROR(RequirePositive("safety_margin_m", safety_margin_m));
  ENGINE_RETURN_IF_ERROR(RequirePositive("v_max_mps", v_max_mps));
  ENGINE_RETURN_IF_ERROR(RequirePositive("laser_range_m", laser_range_m));
  if (horizon_steps < 1 || horizon_steps > 100000)
    return Status::InvalidArgument("horizon_steps", "must be in [1, 100000]");
  if (!std::isfinite(laser_noise_sd_m) || laser_noise_sd_m < 0.0f)
    return Status::InvalidArgument("laser_noise_sd_m", "must be a finite number >= 0");
  if (safety_margin_m <= drone_radius_m && reward_style == RewardStyle::kPaper)
    return Status::InvalidArgument("safety_margin_m", "must exceed drone_radius_m");
  if (goal_x_min_m > goal_x_max_m || goal_y_min_m > goal_y_max_m)
    return Status::InvalidArgument("goal_x_min_m", "goal box ranges must be ordered (min <= max)");
  if (goal_dist_min_m > goal_dist_max_m)
    return Status::InvalidArgument("goal_dist_min_m", "must be <= goal_dist_max_m");
  if (stage1_max_obs < 0 || stage2_min_obs < 0 || stage2_max_obs < stage2_min_obs ||
      stage2_max_obs > 64)
    return Status::InvalidArgument("stage2_max_obs",
                                   "obstacle counts must satisfy 0 <= min <= max <= 64");
  if (obs_width_min_m > obs_width_max_m || obs_height_min_m > obs_height_max_m)
    return Status::InvalidArgument("obs_width_min_m", "obstacle size ranges must be ordered");
  if (!(train_fixed_start_share >= 0.0f && train_fixed_start_share <= 1.0f))
    return Status::InvalidArgument("train_fixed_start_share", "must be in [0, 1]");
  return Status::Ok();
}

EnvConfig PresetPaper() { return EnvConfig{}; }

EnvConfig PresetReference() {
  EnvConfig c;
  c.preset = "reference";
  c.horizon_steps = 251;   // the reference times out once elapsed time > 25 s
  c.goal_radius_m = 0.5f;  // 10 x robot radius
  c.reward_style = RewardStyle::kReference;
  c.swept_collision = false;
  c.train_start = StartRule::kRandomClear;
  c.goal_rule = GoalRule::kBox;
  c.start_clearance_m = 1.0f;
  c.stage1_max_obs = 6;
  return c;
}

StatusOr<EnvConfig> EnvPreset(const std::string& name) {
  if (name == "paper") return PresetPaper();
  if (name == "reference") return PresetReference();
  return Status::InvalidArgument("preset",
                                 "must be \"paper\" or \"reference\", got \"" + name + "\"");
}

}  // namespace engine
