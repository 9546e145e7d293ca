// ReactiveAgent: a scripted reference agent that sees only what a learnt policy sees (position,
// d_g and the 4 lasers) and does not learn: a Bug-style wall follower. It locates the goal from
// the distances it has observed (trilateration of d_g over its own positions; before it has
// moved sideways it assumes the task's layout, goal ahead in +y and near x = 0), heads along the
// axis of the larger remaining offset at the fastest speed its laser in that direction allows,
// and when that way is blocked slides along the obstacle, keeping the side it chose, until the
// way is open and it has cleared the obstacle's corner. The floor a learnt policy must clear.
#pragma once

#include "engine/env/env_config.h"
#include "engine/env/geometry.h"
#include "engine/env/nav_env.h"

namespace engine {

class ReactiveAgent {
 public:
  explicit ReactiveAgent(const EnvConfig& config);

  void Reset();  // a new episode: forget the goal estimate and the wall being followed
  int Decide(const Observation& obs);
  Vec2 goal_estimate() const { return goal_; }

  static constexpr float kBlocked_m = 0.35f;      // a laser shorter than this blocks its way
  static constexpr float kCornerClear_m = 0.25f;  // slide on this far once the way opened

 private:
  void UpdateGoalEstimate(Vec2 p, float d_g);
  // The fastest action along `dir` that keeps drone radius + margin to what that laser sees, or
  // -1 when even the slowest does not.
  int FastestSafe(int dir, const Observation& obs) const;

  EnvConfig config_;
  // Trilateration: the first sample and the normal equations of 2 (p_i - p_0) . g = b_i.
  bool have_first_ = false;
  Vec2 p0_;
  float d0_ = 0.0f;
  double ata_[3] = {0, 0, 0};  // xx, xy, yy
  double atb_[2] = {0, 0};
  Vec2 goal_;
  // Wall following.
  int blocked_dir_ = -1;  // the direction that was blocked; -1 = heading for the goal
  int slide_dir_ = -1;
  float cleared_m_ = 0.0f;  // slid since the blocked way opened
  Vec2 last_p_;
  int stuck_steps_ = 0;
  float best_d_g_ = 0.0f;
};

}  // namespace engine
