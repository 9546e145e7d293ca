#include "engine/rl/evaluator.h"

#include <cmath>

#include <gtest/gtest.h>

#include "tests/engine/rl/tiny_config.h"

namespace engine {
namespace {

TEST(WilsonInterval, MatchesHandComputedValues) {
  // 8/10: centre (0.8 + 1.92/10) / 1.384 = 0.7168, half 1.96 sqrt(0.016 + 0.0096) / 1.384 = 0.2265
  const Interval a = WilsonInterval(8, 10);
  EXPECT_NEAR(a.lo, 0.4902, 1e-3);
  EXPECT_NEAR(a.hi, 0.9433, 1e-3);
  const Interval zero = WilsonInterval(0, 10);  // [0, z^2 / (n + z^2)] = 3.8415 / 13.8415
  EXPECT_NEAR(zero.lo, 0.0, 1e-12);
  EXPECT_NEAR(zero.hi, 0.2775, 1e-3);
  const Interval all = WilsonInterval(100, 100);
  EXPECT_NEAR(all.hi, 1.0, 1e-12);
  EXPECT_NEAR(all.lo, 0.9630, 1e-3);
}

EvalConfig SmallSuite() {
  EvalConfig c;
  c.n_obs = {2, 6};
  c.episodes = 6;
  c.seed = 99;
  c.trace = true;
  return c;
}

TEST(Evaluator, Table2AgentsAreThePapersRows) {
  Model iqn = TinyModel(Algo::kIqn, 1), dqn = TinyModel(Algo::kDqn, 2);
  const std::vector<AgentSpec> agents = Table2Agents(&iqn, &dqn, SmallPilot());
  std::vector<std::string> names;
  for (const AgentSpec& a : agents) names.push_back(a.name);
  EXPECT_EQ(names,
            (std::vector<std::string>{"DQN", "IQN(0.1)", "IQN(0.25)", "IQN(0.5)", "IQN(0.75)",
                                      "IQN(1.0)", "ART-IQN", "Oracle", "Reactive"}));
  EXPECT_FLOAT_EQ(agents[2].pilot.alpha, 0.25f);
  EXPECT_EQ(agents[6].kind, AgentKind::kArt);
  EXPECT_EQ(agents[7].kind, AgentKind::kOracle);
  EXPECT_EQ(agents[8].kind, AgentKind::kReactive);
  EXPECT_EQ(agents[7].model, nullptr);
}

TEST(Evaluator, TableDoesNotDependOnThreadsAndIsDeterministic) {
  Model iqn = TinyModel(Algo::kIqn, 1), dqn = TinyModel(Algo::kDqn, 2);
  const std::vector<AgentSpec> agents = Table2Agents(&iqn, &dqn, SmallPilot());
  EvalConfig one = SmallSuite();
  one.threads = 1;
  EvalConfig two = SmallSuite();
  two.threads = 2;
  StatusOr<EvalResult> a = RunEvaluation(one, agents);
  StatusOr<EvalResult> b = RunEvaluation(two, agents);
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_EQ(a->rows.size(), agents.size() * 2);
  for (size_t i = 0; i < a->rows.size(); ++i) {
    EXPECT_EQ(a->rows[i].agent, b->rows[i].agent);
    EXPECT_EQ(a->rows[i].return_mean, b->rows[i].return_mean);
    EXPECT_EQ(a->rows[i].success_rate, b->rows[i].success_rate);
    EXPECT_NEAR(a->rows[i].success_rate + a->rows[i].collision_rate + a->rows[i].timeout_rate, 1.0,
                1e-12);
  }
}

TEST(Evaluator, EveryAgentMeetsTheSameEnvironments) {
  Model iqn = TinyModel(Algo::kIqn, 1), dqn = TinyModel(Algo::kDqn, 2);
  const std::vector<AgentSpec> agents = Table2Agents(&iqn, &dqn, SmallPilot());
  StatusOr<EvalResult> r = RunEvaluation(SmallSuite(), agents);
  ASSERT_TRUE(r.ok());
  // Group records by (n_obs, episode): the first observation (start, lasers) must agree.
  for (const EpisodeRecord& e : r->episodes) {
    for (const EpisodeRecord& f : r->episodes) {
      if (e.n_obs != f.n_obs || e.episode != f.episode) continue;
      ASSERT_FALSE(e.trace.empty());
      EXPECT_EQ(e.trace[0].x, f.trace[0].x);
      EXPECT_EQ(e.trace[0].lasers, f.trace[0].lasers);
    }
  }
  // Different episodes see different worlds.
  EXPECT_NE(r->episodes[0].trace[0].lasers, r->episodes[1].trace[0].lasers);
}

TEST(Evaluator, ArtAdaptsAlphaWhileFixedAgentsKeepIt) {
  Model iqn = TinyModel(Algo::kIqn, 1);
  PilotConfig pc = SmallPilot();
  pc.ewaf.eta = 200.0f;  // an untrained net's RTV barely moves; a large step makes EWAF visible
  const std::vector<AgentSpec> agents = Table2Agents(&iqn, nullptr, pc);
  StatusOr<EvalResult> r = RunEvaluation(SmallSuite(), agents);
  ASSERT_TRUE(r.ok());
  bool art_moved = false;
  for (const EpisodeRecord& e : r->episodes) {
    const AgentSpec& a = agents[e.agent];
    for (const TraceStep& s : e.trace) {
      if (a.kind == AgentKind::kIqnFixed) {
        EXPECT_FLOAT_EQ(s.alpha, a.pilot.alpha);
      }
      if (a.kind == AgentKind::kArt && s.alpha != e.trace[0].alpha) {
        art_moved = true;
      }
      EXPECT_GE(s.alpha, 0.1f);
      EXPECT_LE(s.alpha, 1.0f);
    }
  }
  EXPECT_TRUE(art_moved);
}

TEST(Evaluator, AFixedMapIsFlownByEveryAgentInEveryEpisode) {
  Model iqn = TinyModel(Algo::kIqn, 1);
  const std::vector<AgentSpec> agents = Table2Agents(&iqn, nullptr, SmallPilot());
  EvalConfig c = SmallSuite();
  c.n_obs = {2, 6, 12};  // not used with a map
  c.map_json = R"({"start": [-1, -3], "goal": [1, 3], "obstacles": [
      {"type": "rect", "center": [0, 0], "size": [2, 0.5]},
      {"type": "polyline", "points": [[-3, 1], [-2, 2]]}]})";
  StatusOr<EvalResult> r = RunEvaluation(c, agents);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  ASSERT_EQ(r->rows.size(), agents.size());                    // one row per agent
  for (const EvalRow& row : r->rows) EXPECT_EQ(row.n_obs, 2);  // the map's obstacle count
  for (const EpisodeRecord& e : r->episodes) {
    ASSERT_FALSE(e.trace.empty());
    EXPECT_FLOAT_EQ(e.trace[0].x, -1.0f);  // the map's start, every time
    EXPECT_FLOAT_EQ(e.trace[0].y, -3.0f);
    EXPECT_EQ(e.world.obstacles.size(), 2u);
    EXPECT_FLOAT_EQ(e.world.goal.x, 1.0f);
  }
  // The Oracle knows this map: it reaches the goal in every episode.
  for (const EvalRow& row : r->rows) {
    if (row.agent == "Oracle") {
      EXPECT_EQ(row.success_rate, 1.0);
    }
  }
  // Same config, same table.
  StatusOr<EvalResult> again = RunEvaluation(c, agents);
  ASSERT_TRUE(again.ok());
  for (size_t i = 0; i < r->rows.size(); ++i)
    EXPECT_EQ(r->rows[i].return_mean, again->rows[i].return_mean);

  c.map_json = R"({"start": [0, -3], "goal": [0, 3], "obstacles": [
      {"type": "rect", "center": [0, 0], "size": [0, 1]}]})";
  EXPECT_EQ(RunEvaluation(c, agents).status().field(), "map.obstacles[0].size");
  c.map_json = "not json";
  EXPECT_EQ(RunEvaluation(c, agents).status().field(), "map");
}

TEST(Evaluator, RejectsBadSuites) {
  Model iqn = TinyModel(Algo::kIqn, 1);
  const std::vector<AgentSpec> agents = Table2Agents(&iqn, nullptr, SmallPilot());
  EvalConfig c = SmallSuite();
  c.episodes = 0;
  EXPECT_EQ(RunEvaluation(c, agents).status().field(), "episodes");
  c = SmallSuite();
  c.n_obs = {100};
  EXPECT_EQ(RunEvaluation(c, agents).status().field(), "n_obs");
  EXPECT_EQ(RunEvaluation(SmallSuite(), {}).status().field(), "agents");
}

}  // namespace
}  // namespace engine
