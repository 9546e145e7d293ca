#include <gtest/gtest.h>

#include "engine/env/nav_env.h"

namespace engine {
namespace {

constexpr float kEps = 1e-5f;

// Both presets use r_d = 0.05 m and d_s = 0.2 m.
TEST(RewardPaper, EveryCase) {
  const EnvConfig c = PresetPaper();
  EXPECT_FLOAT_EQ(NavEnv::Reward(c, Outcome::kCollision, 0.03f), -25.0f);
  EXPECT_FLOAT_EQ(NavEnv::Reward(c, Outcome::kGoal, 1.0f), 50.0f);
  EXPECT_FLOAT_EQ(NavEnv::Reward(c, Outcome::kGoal, 0.1f), 50.0f);         // no near-band deduction
  EXPECT_NEAR(NavEnv::Reward(c, Outcome::kRunning, 0.15f), -0.25f, kEps);  // 5 (0.15 - 0.2)
  EXPECT_NEAR(NavEnv::Reward(c, Outcome::kRunning, 0.06f), -0.7f, kEps);   // 5 (0.06 - 0.2)
  EXPECT_FLOAT_EQ(NavEnv::Reward(c, Outcome::kRunning, 0.3f), -0.1f);
  EXPECT_FLOAT_EQ(NavEnv::Reward(c, Outcome::kRunning, 0.2f), -0.1f);  // the band is open
  // A timeout step earns the reward of where it ends.
  EXPECT_NEAR(NavEnv::Reward(c, Outcome::kTimeout, 0.15f), -0.25f, kEps);
  EXPECT_FLOAT_EQ(NavEnv::Reward(c, Outcome::kTimeout, 2.0f), -0.1f);
}

TEST(RewardReference, EveryCase) {
  const EnvConfig c = PresetReference();
  EXPECT_FLOAT_EQ(NavEnv::Reward(c, Outcome::kTimeout, 0.15f), -0.1f);  // no near-band term
  EXPECT_FLOAT_EQ(NavEnv::Reward(c, Outcome::kCollision, 0.03f), -25.1f);
  EXPECT_FLOAT_EQ(NavEnv::Reward(c, Outcome::kGoal, 1.0f), 49.9f);
  // Surface distance 0.15 - 0.05 = 0.10: -0.1 - 5 (0.2 - 0.1) = -0.6.
  EXPECT_NEAR(NavEnv::Reward(c, Outcome::kRunning, 0.15f), -0.6f, kEps);
  // Surface 0.19: -0.1 - 5 * 0.01 = -0.15.
  EXPECT_NEAR(NavEnv::Reward(c, Outcome::kRunning, 0.24f), -0.15f, kEps);
  // Surface 0.25 >= d_s.
  EXPECT_FLOAT_EQ(NavEnv::Reward(c, Outcome::kRunning, 0.3f), -0.1f);
}

// A world with no obstacles; the drone starts at `start`, the goal is at `goal`.
World OpenWorld(Vec2 start, Vec2 goal) {
  World w;
  w.start = start;
  w.goal = goal;
  w.BuildSegments();
  return w;
}

constexpr int kPlusXFast = 2;  // +x at 1 m/s
constexpr int kPlusYFast = 5;  // +y at 1 m/s
constexpr int kPlusXSlow = 0;
constexpr int kMinusXSlow = 6;

TEST(RewardInStep, CollisionAtTheGoalIsACollision) {
  // The goal hugs the top wall: the step lands 0.01 m from the goal and 0.04 m from the wall.
  for (const EnvConfig& c : {PresetPaper(), PresetReference()}) {
    NavEnv env(c, 1);
    env.ResetToWorld(OpenWorld({0, 3.86f}, {0, 3.97f}));
    const StepResult r = env.Step(kPlusYFast);
    EXPECT_EQ(r.outcome, Outcome::kCollision) << c.preset;
    EXPECT_NEAR(r.clearance_m, 0.04f, 1e-4f);
    EXPECT_FLOAT_EQ(r.reward, c.preset == "paper" ? -25.0f : -25.1f);
  }
}

TEST(RewardInStep, GoalReached) {
  for (const EnvConfig& c : {PresetPaper(), PresetReference()}) {
    NavEnv env(c, 1);
    env.ResetToWorld(OpenWorld({0, 0}, {0.15f, 0}));
    const StepResult r = env.Step(kPlusXFast);  // lands at 0.1, 0.05 from the goal
    EXPECT_EQ(r.outcome, Outcome::kGoal) << c.preset;
    EXPECT_FLOAT_EQ(r.reward, c.preset == "paper" ? 50.0f : 49.9f);
  }
}

TEST(RewardInStep, ReferenceChecksTimeoutBeforeCollision) {
  // The last step of the horizon flies into the +x wall.
  EnvConfig paper = PresetPaper();
  EnvConfig ref = PresetReference();
  paper.horizon_steps = ref.horizon_steps = 1;
  NavEnv p(paper, 1), r(ref, 1);
  const World w = OpenWorld({3.9f, 0}, {0, 3});
  p.ResetToWorld(w);
  r.ResetToWorld(w);
  const StepResult rp = p.Step(kPlusXFast);
  const StepResult rr = r.Step(kPlusXFast);
  EXPECT_EQ(rp.outcome, Outcome::kCollision);
  EXPECT_FLOAT_EQ(rp.reward, -25.0f);
  EXPECT_EQ(rr.outcome, Outcome::kTimeout);
  EXPECT_FLOAT_EQ(rr.reward, -0.1f);
}

TEST(RewardInStep, TimeoutStepRewardPerStyle) {
  // Slide along the top wall 0.15 m below it (in the near band) for H = 3 steps.
  for (const EnvConfig& base : {PresetPaper(), PresetReference()}) {
    EnvConfig c = base;
    c.horizon_steps = 3;
    NavEnv env(c, 1);
    env.ResetToWorld(OpenWorld({0, 3.85f}, {-3, 0}));
    const bool paper = c.preset == "paper";
    const float near = paper ? -0.25f : -0.6f;
    for (int t = 1; t <= 3; ++t) {
      const StepResult r = env.Step(t == 2 ? kMinusXSlow : kPlusXSlow);
      EXPECT_NEAR(r.clearance_m, 0.15f, 1e-4f);
      if (t < 3) {
        EXPECT_EQ(r.outcome, Outcome::kRunning);
        EXPECT_NEAR(r.reward, near, 1e-3f) << c.preset << " step " << t;
      } else {
        EXPECT_EQ(r.outcome, Outcome::kTimeout);
        // Paper: the position's reward; reference: the bare step penalty.
        EXPECT_NEAR(r.reward, paper ? -0.25f : -0.1f, 1e-3f) << c.preset;
      }
    }
  }
}

}  // namespace
}  // namespace engine
