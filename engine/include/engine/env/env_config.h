// EnvConfig: every constant of the navigation task, with the paper's values as defaults and the
// reference code's values in PresetReference(). Plain data; Validate() before use.
#pragma once

#include <string>

#include "engine/status.h"

namespace engine {

enum class RewardStyle {
  kPaper = 0,      // exactly the paper's equation: 50 | 5(d_o - d_s) | -25 | -0.1
  kReference = 1,  // the reference code: -0.1 step penalty added to every case, timeout first
};

enum class StartRule {
  kFixed = 0,        // start at `start_x_m, start_y_m` (paper: fixed start point)
  kRandomClear = 1,  // reference training: x U[-2,2], y U[-3.5,3.5], >= 1 m from every segment
};

// Where the goal is drawn. The paper gives only "d_g ~ U[5, 7] m" from a fixed start; the
// observation carries no goal direction, so a goal anywhere on that ring would be a search
// problem the paper does not describe. Both presets therefore use the reference's goal box
// (d_g in [5, 6.02] m from (0, -3)); the ring is available as kDistance.
enum class GoalRule {
  kDistance = 0,  // d_g ~ U[goal_dist_min_m, goal_dist_max_m] from the start, y in [2, 3.5]
  kBox = 1,       // reference: x U[-0.5, 0.5], y U[2, 3]
};

struct EnvConfig {
  std::string preset = "paper";
  // World.
  float arena_half_width_m = 4.0f;
  float dt_s = 0.1f;             // control period T
  int horizon_steps = 200;       // H: timeout after this many steps
  float goal_radius_m = 0.1f;    // d_f
  float drone_radius_m = 0.05f;  // r_d
  float safety_margin_m = 0.2f;  // d_s
  float v_max_mps = 1.0f;        // v_m
  // Lasers.
  float laser_range_m = 4.0f;
  float laser_noise_sd_m = 0.01f;
  // Rules.
  RewardStyle reward_style = RewardStyle::kPaper;
  bool swept_collision = true;  // false = the reference's check at the next position only
  StartRule train_start = StartRule::kFixed;
  // With kRandomClear: the share of training episodes that start at the fixed (evaluation) start
  // instead, drawn per episode. 0 (the presets) draws nothing, so seeds keep their worlds.
  float train_fixed_start_share = 0.0f;
  GoalRule goal_rule = GoalRule::kBox;
  float start_x_m = 0.0f;
  float start_y_m = -3.0f;
  float goal_x_min_m = -0.5f, goal_x_max_m = 0.5f;  // GoalRule::kBox (the reference's box)
  float goal_y_min_m = 2.0f, goal_y_max_m = 3.0f;
  float goal_dist_min_m = 5.0f;
  float goal_dist_max_m = 7.0f;
  float start_clearance_m = 0.5f;  // obstacles closer than this to a fixed start are redrawn
  bool eval_start_clear = true;    // false reproduces the reference (start may be inside one)
  // Random obstacles (axis-aligned rectangles, as the reference draws them).
  float obs_width_min_m = 0.4f, obs_width_max_m = 1.0f;
  float obs_height_min_m = 0.2f, obs_height_max_m = 0.8f;
  float obs_cx_min_m = -3.5f, obs_cx_max_m = 3.5f;
  float obs_cy_min_m = -3.0f, obs_cy_max_m = 1.5f;
  // Curriculum: stage 1 draws n_obs in [0, stage1_max_obs], stage 2 in [stage2_min_obs,
  // stage2_max_obs].
  int stage1_max_obs = 5;
  int stage2_min_obs = 6;
  int stage2_max_obs = 12;

  Status Validate() const;
};

EnvConfig PresetPaper();
EnvConfig PresetReference();
// "paper" or "reference"; InvalidArgument(field "preset") otherwise.
StatusOr<EnvConfig> EnvPreset(const std::string& name);

}  // namespace engine
