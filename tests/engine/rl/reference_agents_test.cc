// The agents that do not learn (Oracle, Reactive) and the navigation diagnostics of Table II,
// on hand-made worlds whose answers are known.
#include <cmath>

#include <gtest/gtest.h>

#include "engine/env/nav_env.h"
#include "engine/rl/evaluator.h"
#include "engine/rl/oracle_agent.h"
#include "engine/rl/reactive_agent.h"

namespace engine {
namespace {

World MakeWorld(std::vector<Obstacle> obstacles, Vec2 start = {0, -3}, Vec2 goal = {0, 3}) {
  World w;
  w.obstacles = std::move(obstacles);
  w.start = start;
  w.goal = goal;
  w.BuildSegments();
  return w;
}

EnvConfig Reference() {
  EnvConfig c = PresetReference();
  c.laser_noise_sd_m = 0.0f;  // the hand-made answers below assume exact ranges
  return c;
}

// Flies `decide` in `world` until the episode ends; returns the outcome and the path.
template <class Decide>
Outcome Fly(const EnvConfig& c, const World& world, Decide decide, std::vector<Vec2>* path) {
  NavEnv env(c, 1);
  Observation obs = env.ResetToWorld(world);
  StepResult step;
  do {
    step = env.Step(decide(obs, env.position()));
    obs = step.obs;
    if (path) path->push_back(env.position());
  } while (!step.done());
  return step.outcome;
}

TEST(StraightLine, BlockedOnlyWhenTheCorridorTouchesAnObstacle) {
  const EnvConfig c = Reference();
  EXPECT_FALSE(StraightLineBlocked(MakeWorld({}), c));
  EXPECT_TRUE(StraightLineBlocked(MakeWorld({MakeRect(0, 0, 1, 0.4f)}), c));
  // Beside the line: its edge at x = 0.06 is 0.06 m away, more than r_d = 0.05.
  EXPECT_FALSE(StraightLineBlocked(MakeWorld({MakeRect(0.56f, 0, 1, 0.4f)}), c));
  // 0.04 m away: the drone's disc would touch it.
  EXPECT_TRUE(StraightLineBlocked(MakeWorld({MakeRect(0.54f, 0, 1, 0.4f)}), c));
  // Inside the goal disc (radius 0.5 m) the line is no longer flown: an obstacle there does not
  // block it.
  EXPECT_FALSE(StraightLineBlocked(MakeWorld({MakeRect(0, 2.7f, 0.2f, 0.2f)}), c));
  const Segment corridor = StraightCorridor(MakeWorld({}), 0.5f);
  EXPECT_FLOAT_EQ(corridor.b.y, 2.5f);
}

TEST(Oracle, FliesAroundABlockingWallAndReportsTheGridLength) {
  const EnvConfig c = Reference();
  // A wall across the line from x = -1.5 to 2.5: the shortest way is round its left end.
  const World w = MakeWorld({MakeRect(0.5f, 0, 4, 0.4f)});
  OracleAgent oracle(c);
  ASSERT_TRUE(oracle.Plan(w));
  // L1 length: 1.61 left (1.5 + keep-out 0.11), then up and back right to the goal cells' disc
  // (radius 0.475) at its lower-left point (-0.336, 2.664): 1.61 + 1.274 + 5.664 = 8.55 m.
  EXPECT_NEAR(oracle.path_length_m(), 8.55f, 0.1f);
  std::vector<Vec2> path;
  EXPECT_EQ(Fly(
                c, w, [&](const Observation&, Vec2 p) { return oracle.Decide(p); }, &path),
            Outcome::kGoal);
  float min_x = 0;
  for (Vec2 p : path) min_x = std::fmin(min_x, p.x);
  EXPECT_LT(min_x, -1.5f);  // went round the left end
  // At 1 m/s an L1 path of L metres takes L / 0.1 steps; the greedy flight is within 15%.
  EXPECT_LT(static_cast<float>(path.size()), 1.15f * oracle.path_length_m() / 0.1f + 5.0f);
}

TEST(Oracle, KnowsAnEnclosedGoalIsUnsolvable) {
  const EnvConfig c = Reference();
  // A closed box round the goal.
  const World w = MakeWorld({MakeRect(0, 3, 1.6f, 1.2f)}, {0, -3}, {0, 3});
  OracleAgent oracle(c);
  EXPECT_FALSE(oracle.Plan(w));
  EXPECT_FALSE(std::isfinite(oracle.path_length_m()));
  // It still flies (and never into the wall): the episode times out.
  EXPECT_EQ(Fly(
                c, w, [&](const Observation&, Vec2 p) { return oracle.Decide(p); }, nullptr),
            Outcome::kTimeout);
}

TEST(Oracle, SolvesTheUShape) {
  EnvConfig c = Reference();
  const World w = MakeUShapeWorld(c);
  OracleAgent oracle(c);
  ASSERT_TRUE(oracle.Plan(w));
  EXPECT_EQ(Fly(
                c, w, [&](const Observation&, Vec2 p) { return oracle.Decide(p); }, nullptr),
            Outcome::kGoal);
}

// Clipping a corner beside the ray is an unseen collision: Reactive flies straight up past a box
// whose edge is 0.03 m beside its centre line, which the +y ray never shows.
TEST(Diagnostics, ACornerBesideTheRayIsAnUnseenCollision) {
  const EnvConfig c = Reference();
  ScenarioSpec spec;
  spec.kind = ScenarioKind::kMap;
  spec.map_json = WorldToJson(MakeWorld({MakeRect(0.53f, -2, 1, 0.4f)}));
  const AgentSpec reactive{"Reactive", AgentKind::kReactive, nullptr, PilotConfig{}};
  const EpisodeRecord rec = RunAgentEpisode(c, spec, 1, 2, reactive, false);
  EXPECT_EQ(rec.outcome, Outcome::kCollision);
  EXPECT_TRUE(rec.unseen_collision);
  EXPECT_LT(rec.steps, 15);  // at the box, 1 m up
}

TEST(Reactive, LocatesTheGoalOnceItHasMovedAlongBothAxes) {
  const EnvConfig c = Reference();
  ReactiveAgent agent(c);
  const Vec2 goal{0.3f, 2.4f};
  auto obs_at = [&](Vec2 p) {
    Observation o{};
    o[0] = p.x;
    o[1] = p.y;
    o[2] = std::hypot(goal.x - p.x, goal.y - p.y);
    for (int i = 3; i < 7; ++i) o[i] = 4.0f;  // open space
    return o;
  };
  agent.Decide(obs_at({0, -3}));
  EXPECT_FLOAT_EQ(agent.goal_estimate().x, 0.0f);  // prior: straight ahead
  agent.Decide(obs_at({0, -2}));
  // Along y only: the height is known, the side is taken nearer x = 0 (here right: |0.3| both
  // ways, so either is allowed), the offset magnitude is exact.
  EXPECT_NEAR(agent.goal_estimate().y, goal.y, 1e-3);
  EXPECT_NEAR(std::fabs(agent.goal_estimate().x), 0.3f, 1e-3);
  agent.Decide(obs_at({-0.5f, -2}));
  EXPECT_NEAR(agent.goal_estimate().x, goal.x, 1e-3);
  EXPECT_NEAR(agent.goal_estimate().y, goal.y, 1e-3);
  agent.Reset();
  agent.Decide(obs_at({1, 1}));
  EXPECT_FLOAT_EQ(agent.goal_estimate().x, 1.0f);  // forgotten
}

TEST(Reactive, SlidesAlongABlockingWallAndReachesTheGoal) {
  const EnvConfig c = Reference();
  const World w = MakeWorld({MakeRect(0.3f, 0, 2.0f, 0.4f)});
  ReactiveAgent agent(c);
  std::vector<Vec2> path;
  EXPECT_EQ(Fly(
                c, w, [&](const Observation& o, Vec2) { return agent.Decide(o); }, &path),
            Outcome::kGoal);
  float max_dev = 0;
  for (Vec2 p : path) max_dev = std::fmax(max_dev, std::fabs(p.x));
  EXPECT_GT(max_dev, 0.7f);  // round an end of the 2 m wall, not through it
}

// An evaluation's diagnostics, recounted from its own episodes.
TEST(Diagnostics, DetourShareAndLineSplitsAreRecountedFromTheEpisodes) {
  EvalConfig ec;
  ec.env = PresetReference();
  ec.n_obs = {6, 12};
  ec.episodes = 30;
  ec.seed = 31;
  const std::vector<AgentSpec> agents = Table2Agents(nullptr, nullptr, PilotConfig{});
  ASSERT_EQ(agents.size(), 2u);  // Oracle and Reactive need no model
  StatusOr<EvalResult> r = RunEvaluation(ec, agents);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  for (const EvalRow& row : r->rows) {
    int successes = 0, detours = 0, blocked = 0, blocked_goals = 0, unseen = 0;
    for (const EpisodeRecord& e : r->episodes) {
      if (agents[e.agent].name != row.agent || e.n_obs != row.n_obs) continue;
      const bool goal = e.outcome == Outcome::kGoal;
      successes += goal ? 1 : 0;
      detours += goal && e.max_deviation_m > kDetourMin_m ? 1 : 0;
      blocked += e.line_blocked ? 1 : 0;
      blocked_goals += e.line_blocked && goal ? 1 : 0;
      unseen += e.unseen_collision ? 1 : 0;
      EXPECT_TRUE(!e.unseen_collision || e.outcome == Outcome::kCollision);
    }
    EXPECT_EQ(row.unseen_collisions, unseen);
    EXPECT_EQ(row.successes, successes);
    EXPECT_EQ(row.detours, detours);
    if (successes > 0) {
      EXPECT_DOUBLE_EQ(row.detour_share, static_cast<double>(detours) / successes);
    }
    EXPECT_EQ(row.line_blocked.episodes, blocked);
    EXPECT_EQ(row.line_blocked.successes, blocked_goals);
    EXPECT_EQ(row.line_blocked.episodes + row.line_free.episodes, row.episodes);
    const Interval ci = WilsonInterval(blocked_goals, blocked);
    EXPECT_DOUBLE_EQ(row.line_blocked.success_ci.lo, ci.lo);
    EXPECT_DOUBLE_EQ(row.line_blocked.success_ci.hi, ci.hi);
  }
  // The line is blocked on the same maps for every agent: the worlds are paired.
  for (int k = 0; k < 2; ++k)
    EXPECT_EQ(r->rows[k].line_blocked.episodes, r->rows[2 + k].line_blocked.episodes);
  // Oracle: every map of the suite is solvable, and a blocked line forces a detour sometimes.
  EXPECT_EQ(r->rows[0].success_rate, 1.0);
  EXPECT_EQ(r->rows[1].success_rate, 1.0);
  EXPECT_GT(r->rows[1].detours, 0);
}

}  // namespace
}  // namespace engine
