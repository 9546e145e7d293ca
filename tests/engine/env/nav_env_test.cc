#include "engine/env/nav_env.h"

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>
#include <vector>

#include <gtest/gtest.h>

// Counts heap allocations so the test can prove Step() makes none. Replacing the global
// allocation functions is the only way to observe them; it is confined to this test binary. They
// are kept out of line so GCC does not pair an inlined free() with a `new` expression and warn
// (-Wmismatched-new-delete).
namespace {
std::atomic<long> allocation_count{0};
}  // namespace

__attribute__((noinline)) void* operator new(std::size_t size) {
  allocation_count.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
__attribute__((noinline)) void operator delete(void* p) noexcept { std::free(p); }
__attribute__((noinline)) void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace engine {
namespace {

constexpr int kPlusXFast = 2;
constexpr int kPlusYFast = 5;
constexpr int kMinusXFast = 8;

World MakeTestWorld(float half_width_m, std::vector<Obstacle> obstacles, Vec2 start, Vec2 goal) {
  World w;
  w.arena_half_width_m = half_width_m;
  w.obstacles = std::move(obstacles);
  w.start = start;
  w.goal = goal;
  w.BuildSegments();
  return w;
}

EnvConfig Noiseless() {
  EnvConfig c = PresetPaper();
  c.laser_noise_sd_m = 0.0f;
  return c;
}

ScenarioSpec Training(int stage) {
  ScenarioSpec s;
  s.kind = ScenarioKind::kTraining;
  s.stage = stage;
  return s;
}

void ExpectObs(const Observation& o, const std::array<float, kObsDim>& expected) {
  for (int i = 0; i < kObsDim; ++i) EXPECT_NEAR(o[i], expected[i], 1e-5f) << "obs[" << i << "]";
}

TEST(NavEnv, ObservationLayout) {
  NavEnv env(Noiseless(), 1);
  const Observation o0 = env.ResetToWorld(
      MakeTestWorld(4.0f, {MakeRect(2, 0, 1, 1)}, /*start=*/{0, 0}, /*goal=*/{3, 4}));
  // [px, py, d_g, r(+x), r(+y), r(-x), r(-y)]
  ExpectObs(o0, {0, 0, 5, 1.5f, 4, 4, 4});
  const StepResult r = env.Step(kPlusYFast);
  EXPECT_EQ(r.outcome, Outcome::kRunning);
  ExpectObs(r.obs, {0, 0.1f, std::sqrt(9.0f + 3.9f * 3.9f), 1.5f, 3.9f, 4, 4});
  EXPECT_NEAR(r.clearance_m, 1.5f, 1e-5f);
  EXPECT_EQ(env.steps(), 1);
  EXPECT_NEAR(env.elapsed_s(), 0.1f, 1e-6f);
  EXPECT_NEAR(env.position().y, 0.1f, 1e-6f);
  const std::array<float, 4> lasers = env.last_lasers();
  for (int i = 0; i < 4; ++i) EXPECT_EQ(lasers[i], r.obs[3 + i]);
}

TEST(NavEnv, LaserNoiseHasTheConfiguredSd) {
  const EnvConfig c = PresetPaper();
  ASSERT_EQ(c.laser_noise_sd_m, 0.01f);
  NavEnv env(c, 3);
  // A 3 m arena so no beam is near the 4 m clip: exact readings 1.5, 3, 3, 3.
  env.ResetToWorld(MakeTestWorld(3.0f, {MakeRect(2, 0, 1, 1)}, {0, 0}, {0, 2}));
  const float exact[4] = {1.5f, 3, 3, 3};
  const int n = 20000;
  double sum[4] = {}, sum2[4] = {};
  for (int i = 0; i < n; ++i) {
    const Observation o = env.Observe();
    for (int k = 0; k < 4; ++k) {
      const double e = static_cast<double>(o[3 + k]) - static_cast<double>(exact[k]);
      sum[k] += e;
      sum2[k] += e * e;
    }
  }
  for (int k = 0; k < 4; ++k) {
    const double mean = sum[k] / n;
    const double sd = std::sqrt(sum2[k] / n - mean * mean);
    EXPECT_NEAR(mean, 0.0, 3e-4) << k;  // 4 standard errors
    EXPECT_NEAR(sd, 0.01, 4e-4) << k;
  }
}

TEST(NavEnv, NoisyReadingsAreClippedToZeroAndRange) {
  NavEnv env(PresetPaper(), 5);
  // 0.5 mm from the +x wall (half the draws go negative) and exactly 4 m from the +y/-y walls
  // (half the draws exceed the range).
  env.ResetToWorld(MakeTestWorld(4.0f, {}, {3.9995f, 0}, {0, 2}));
  int zeros = 0, at_range = 0, beyond_range_at_range = 0;
  const int n = 4000;
  for (int i = 0; i < n; ++i) {
    const Observation o = env.Observe();
    for (int k = 3; k < kObsDim; ++k) {
      ASSERT_GE(o[k], 0.0f);
      ASSERT_LE(o[k], 4.0f);
    }
    zeros += o[3] == 0.0f;
    at_range += o[4] == 4.0f;
    beyond_range_at_range += o[5] == 4.0f;
  }
  EXPECT_NEAR(zeros, n * 0.48, n * 0.05);  // P(N(0.0005, 0.01) < 0) = 0.48
  EXPECT_NEAR(at_range, n * 0.5, n * 0.05);
  // The -x wall is 8 m away: the exact reading is the range, and its noise is clipped the same.
  EXPECT_NEAR(beyond_range_at_range, n * 0.5, n * 0.05);
}

TEST(NavEnv, TimeoutAtTheHorizon) {
  EnvConfig c = Noiseless();
  c.horizon_steps = 5;
  NavEnv env(c, 1);
  env.ResetToWorld(MakeTestWorld(4.0f, {}, {0, 0}, {0, 3}));
  for (int t = 1; t <= 5; ++t) {
    const StepResult r = env.Step(t % 2 ? kPlusXFast : kMinusXFast);
    EXPECT_EQ(r.outcome, t < 5 ? Outcome::kRunning : Outcome::kTimeout) << t;
    EXPECT_FLOAT_EQ(r.reward, -0.1f);
  }
  EXPECT_EQ(env.steps(), 5);
  EXPECT_NEAR(env.elapsed_s(), 0.5f, 1e-6f);
  EXPECT_STREQ(OutcomeName(Outcome::kTimeout), "timeout");
}

TEST(NavEnv, ResetPlacesTheDroneAtTheStart) {
  NavEnv env(PresetPaper(), 11);
  StatusOr<Observation> o = env.Reset(Training(2));
  ASSERT_TRUE(o.ok());
  EXPECT_EQ(env.steps(), 0);
  EXPECT_EQ(env.position().x, env.world().start.x);
  EXPECT_EQ(env.position().y, env.world().start.y);
  EXPECT_EQ((*o)[0], env.world().start.x);
  EXPECT_EQ((*o)[1], env.world().start.y);
  EXPECT_GE(env.world().obstacles.size(), 6u);
  EXPECT_FALSE(env.Reset(Training(3)).ok());
}

// Runs `steps` steps of a fixed action sequence, resetting after each episode, and returns every
// number the env produced.
std::vector<float> Trajectory(NavEnv* env, int steps) {
  std::vector<float> out;
  Rng actions(99);
  EXPECT_TRUE(env->Reset(Training(2)).ok());
  for (int i = 0; i < steps; ++i) {
    const StepResult r = env->Step(static_cast<int>(actions.UniformInt(0, kNumActions - 1)));
    out.insert(out.end(), r.obs.begin(), r.obs.end());
    out.push_back(r.reward);
    out.push_back(static_cast<float>(r.outcome));
    if (r.done()) {
      EXPECT_TRUE(env->Reset(Training(2)).ok());
    }
  }
  return out;
}

TEST(NavEnv, SameSeedSameTrajectory) {
  NavEnv a(PresetPaper(), 42), b(PresetPaper(), 42), c(PresetPaper(), 43);
  const std::vector<float> ta = Trajectory(&a, 3000);
  EXPECT_EQ(ta, Trajectory(&b, 3000));
  EXPECT_NE(ta, Trajectory(&c, 3000));
}

TEST(NavEnv, RngStateRoundTripContinuesIdentically) {
  NavEnv a(PresetPaper(), 7);
  ASSERT_TRUE(a.Reset(Training(2)).ok());
  const RngState saved = a.rng_state();  // includes a pending spare normal
  NavEnv b(PresetPaper(), 1234);
  b.ResetToWorld(a.world());
  b.set_rng_state(saved);
  Rng actions(5);
  for (int i = 0; i < 150; ++i) {
    const int action = static_cast<int>(actions.UniformInt(0, kNumActions - 1));
    const StepResult ra = a.Step(action);
    const StepResult rb = b.Step(action);
    ASSERT_EQ(ra.obs, rb.obs) << i;
    ASSERT_EQ(ra.reward, rb.reward);
    ASSERT_EQ(ra.outcome, rb.outcome);
    if (ra.done()) break;
  }
  EXPECT_EQ(a.rng_state().s[0], b.rng_state().s[0]);
}

TEST(NavEnv, StepAgreesWithThePublicKernels) {
  // Step fuses the swept and end-point clearances into one pass; both rules must agree with the
  // public kernels on random play.
  for (bool swept : {true, false}) {
    EnvConfig c = PresetPaper();
    c.swept_collision = swept;
    NavEnv env(c, 21);
    ASSERT_TRUE(env.Reset(Training(2)).ok());
    Rng actions(8);
    int collisions = 0;
    for (int i = 0; i < 5000; ++i) {
      const Vec2 p0 = env.position();
      const StepResult r = env.Step(static_cast<int>(actions.UniformInt(0, kNumActions - 1)));
      const Vec2 p1 = env.position();
      ASSERT_NEAR(r.clearance_m, ClearanceAt(env.world(), p1), 1e-6f);
      const float d = swept ? SweptClearance(env.world(), p0, p1) : ClearanceAt(env.world(), p1);
      ASSERT_EQ(r.outcome == Outcome::kCollision, d <= c.drone_radius_m) << i;
      collisions += r.outcome == Outcome::kCollision;
      if (r.done()) {
        ASSERT_TRUE(env.Reset(Training(2)).ok());
      }
    }
    EXPECT_GT(collisions, 5);
  }
}

TEST(NavEnv, SweptCollisionStopsTunnellingThroughAThinWall) {
  // A zero-thickness wall along y = 0. With r_d = 0.05 m a 0.1 m step (1 m/s, T = 0.1 s) cannot
  // jump it even with the point check: the landing point is within 0.1 - 0.05 of the wall. A
  // 0.25 m step (1 m/s for T = 0.25 s) can: it starts 0.12 m below and lands 0.13 m above.
  const World wall =
      MakeTestWorld(4.0f, {MakePolyline({{-1, 0}, {1, 0}}, false)}, {0, -0.12f}, {0, 3});
  EnvConfig swept = Noiseless();
  swept.dt_s = 0.25f;
  EnvConfig point = swept;
  point.swept_collision = false;
  NavEnv s(swept, 1), p(point, 1);
  s.ResetToWorld(wall);
  p.ResetToWorld(wall);
  const StepResult rs = s.Step(kPlusYFast);
  const StepResult rp = p.Step(kPlusYFast);
  EXPECT_EQ(rs.outcome, Outcome::kCollision);
  EXPECT_FLOAT_EQ(rs.reward, -25.0f);
  EXPECT_EQ(rp.outcome, Outcome::kRunning);  // tunnelled: now on the far side
  EXPECT_NEAR(p.position().y, 0.13f, 1e-5f);
  EXPECT_NEAR(rp.clearance_m, 0.13f, 1e-5f);

  // At T = 0.1 s both rules catch the crossing.
  EnvConfig point_default = Noiseless();
  point_default.swept_collision = false;
  NavEnv q(point_default, 1);
  q.ResetToWorld(
      MakeTestWorld(4.0f, {MakePolyline({{-1, 0}, {1, 0}}, false)}, {0, -0.051f}, {0, 3}));
  EXPECT_EQ(q.Step(kPlusYFast).outcome, Outcome::kCollision);
}

TEST(NavEnv, StepAfterDoneRepeatsTheLastResult) {
  NavEnv env(Noiseless(), 1);
  env.ResetToWorld(MakeTestWorld(4.0f, {}, {3.9f, 0}, {0, 3}));
  const StepResult last = env.Step(kPlusXFast);
  ASSERT_EQ(last.outcome, Outcome::kCollision);
#ifdef NDEBUG
  const StepResult again = env.Step(kPlusXFast);
  EXPECT_TRUE(again.done());
  EXPECT_EQ(again.outcome, last.outcome);
  EXPECT_EQ(again.obs, last.obs);
  EXPECT_EQ(env.steps(), 1);
#else
  EXPECT_DEATH(env.Step(kPlusXFast), "");
#endif
}

TEST(NavEnv, StepDoesNotAllocate) {
  NavEnv env(PresetPaper(), 9);
  ASSERT_TRUE(env.Reset(Training(2)).ok());
  Rng actions(3);
  long step_allocations = 0;
  for (int i = 0; i < 20000; ++i) {
    const int action = static_cast<int>(actions.UniformInt(0, kNumActions - 1));
    const long before = allocation_count.load();
    const StepResult r = env.Step(action);
    step_allocations += allocation_count.load() - before;
    if (r.done()) {
      ASSERT_TRUE(env.Reset(Training(2)).ok());
    }
  }
  EXPECT_EQ(step_allocations, 0);
  // The counter works: a reset builds a world on the heap.
  const long before = allocation_count.load();
  ASSERT_TRUE(env.Reset(Training(2)).ok());
  EXPECT_GT(allocation_count.load(), before);
}

}  // namespace
}  // namespace engine
