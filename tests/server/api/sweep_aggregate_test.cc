// The sweep's aggregate table on hand-computed numbers: cells group the points by every grid
// axis but seed, only succeeded runs count, and each metric is a mean over seeds with its
// Student-t 95% interval (none for a single seed).
#include "server/api/sweep_aggregate.h"

#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

namespace server {
namespace {

using nlohmann::json;

AggregatePoint TrainPoint(const json& values, int64_t run_id, const std::string& status,
                          double success_rate, double ret = 0.0, double fps = 100.0) {
  AggregatePoint p;
  p.values = values;
  p.run_id = run_id;
  p.status = status;
  p.summary = {
      {"type", "episode"}, {"success_rate", success_rate}, {"return", ret}, {"frames_per_s", fps}};
  return p;
}

// The cell whose values are `values`; fails the test when there is none.
json CellOf(const json& aggregate, const json& values) {
  for (const json& cell : aggregate["cells"])
    if (cell["values"] == values) return cell;
  ADD_FAILURE() << "no cell " << values.dump() << " in " << aggregate.dump();
  return json::object();
}

TEST(SweepAggregateTest, ThreeSeedsGiveTheirMeanAndStudentTInterval) {
  const json grid = {{"seed", {1, 2, 3}}, {"far_start", {true}}};
  const std::vector<AggregatePoint> points = {
      TrainPoint({{"far_start", true}, {"seed", 1}}, 11, "succeeded", 0.2, -1.0, 100.0),
      TrainPoint({{"far_start", true}, {"seed", 2}}, 12, "succeeded", 0.4, 2.0, 200.0),
      TrainPoint({{"far_start", true}, {"seed", 3}}, 13, "succeeded", 0.9, 5.0, 300.0),
  };
  const json agg = SweepAggregate("train", grid, points);
  EXPECT_EQ(agg["axes"], json::array({"far_start"}));
  EXPECT_EQ(agg["seed_axis"], "seed");
  EXPECT_EQ(agg["metrics"], json::array({"success_rate", "return", "frames_per_s"}));
  ASSERT_EQ(agg["cells"].size(), 1u);
  const json& cell = agg["cells"][0];
  EXPECT_EQ(cell["values"], (json{{"far_start", true}}));
  EXPECT_EQ(cell["run_ids"], json::array({11, 12, 13}));
  EXPECT_EQ(cell["n"], 3);
  EXPECT_EQ(cell["not_succeeded"], 0);
  // sd = sqrt((0.09 + 0.01 + 0.16) / 2) = 0.36056; half-width 4.3027 * 0.36056 / sqrt(3).
  const json& s = cell["metrics"]["success_rate"];
  EXPECT_EQ(s["n"], 3);
  EXPECT_NEAR(s["mean"].get<double>(), 0.5, 1e-12);
  EXPECT_NEAR(s["sd"].get<double>(), 0.36056, 1e-5);
  EXPECT_NEAR(s["lo"].get<double>(), 0.5 - 0.8957, 1e-4);
  EXPECT_NEAR(s["hi"].get<double>(), 0.5 + 0.8957, 1e-4);
  // return -1, 2, 5: mean 2, sd 3, half-width 4.3027 * 3 / sqrt(3) = 7.4525.
  const json& r = cell["metrics"]["return"];
  EXPECT_NEAR(r["mean"].get<double>(), 2.0, 1e-12);
  EXPECT_NEAR(r["sd"].get<double>(), 3.0, 1e-12);
  EXPECT_NEAR(r["hi"].get<double>() - r["mean"].get<double>(), 7.4525, 1e-4);
  EXPECT_NEAR(cell["metrics"]["frames_per_s"]["mean"].get<double>(), 200.0, 1e-9);
}

TEST(SweepAggregateTest, OneSeedHasAMeanAndNoInterval) {
  const json grid = {{"seed", {1}}};
  const json agg = SweepAggregate("train", grid, {TrainPoint({{"seed", 1}}, 5, "succeeded", 0.75)});
  ASSERT_EQ(agg["cells"].size(), 1u);
  EXPECT_EQ(agg["axes"], json::array());
  const json& s = agg["cells"][0]["metrics"]["success_rate"];
  EXPECT_EQ(s["n"], 1);
  EXPECT_DOUBLE_EQ(s["mean"].get<double>(), 0.75);
  EXPECT_TRUE(s["sd"].is_null());
  EXPECT_TRUE(s["lo"].is_null());
  EXPECT_TRUE(s["hi"].is_null());
}

TEST(SweepAggregateTest, OnlySucceededRunsCountAndTheOthersAreNamed) {
  const json grid = {{"seed", {1, 2, 3, 4}}};
  std::vector<AggregatePoint> points = {
      TrainPoint({{"seed", 1}}, 1, "succeeded", 0.2),
      TrainPoint({{"seed", 2}}, 2, "failed", 0.0),  // its last summary must not count
      TrainPoint({{"seed", 3}}, 3, "running", 0.9),
      TrainPoint({{"seed", 4}}, 4, "succeeded", 0.6),
  };
  AggregatePoint deleted;
  deleted.values = {{"seed", 5}};
  deleted.status = "deleted";
  points.push_back(deleted);
  const json cell = SweepAggregate("train", grid, points)["cells"][0];
  EXPECT_EQ(cell["run_ids"], json::array({1, 2, 3, 4}));  // the deleted point has no run
  EXPECT_EQ(cell["succeeded_run_ids"], json::array({1, 4}));
  EXPECT_EQ(cell["n"], 2);
  EXPECT_EQ(cell["not_succeeded"], 3);
  const json& s = cell["metrics"]["success_rate"];
  EXPECT_EQ(s["n"], 2);
  EXPECT_NEAR(s["mean"].get<double>(), 0.4, 1e-12);
  // sd of 0.2, 0.6 = 0.28284; half-width 12.7062 * 0.28284 / sqrt(2) = 2.54124.
  EXPECT_NEAR(s["hi"].get<double>(), 0.4 + 2.54124, 1e-4);
}

TEST(SweepAggregateTest, NoSucceededRunLeavesTheMeanNull) {
  const json cell = SweepAggregate("train", {{"seed", {1}}},
                                   {TrainPoint({{"seed", 1}}, 1, "queued", 0.0)})["cells"][0];
  EXPECT_EQ(cell["n"], 0);
  EXPECT_EQ(cell["not_succeeded"], 1);
  EXPECT_EQ(cell["metrics"]["return"]["n"], 0);
  EXPECT_TRUE(cell["metrics"]["return"]["mean"].is_null());
}

TEST(SweepAggregateTest, CellsGroupOverTwoAxesOtherThanSeed) {
  const json grid = {{"far_start", {true, false}}, {"n_step", {1, 3}}, {"seed", {1, 2}}};
  std::vector<AggregatePoint> points;
  int64_t id = 1;
  // success_rate = (far_start ? 0.5 : 0) + n_step / 10 + seed / 100: each cell's mean is known.
  for (bool far : {true, false})
    for (int n_step : {1, 3})
      for (int seed : {1, 2}) {
        const double rate = (far ? 0.5 : 0.0) + n_step / 10.0 + seed / 100.0;
        points.push_back(TrainPoint({{"far_start", far}, {"n_step", n_step}, {"seed", seed}}, id++,
                                    "succeeded", rate));
      }
  const json agg = SweepAggregate("train", grid, points);
  EXPECT_EQ(agg["axes"], json::array({"far_start", "n_step"}));
  ASSERT_EQ(agg["cells"].size(), 4u);
  // In grid order: (true, 1), (true, 3), (false, 1), (false, 3).
  EXPECT_EQ(agg["cells"][0]["values"], (json{{"far_start", true}, {"n_step", 1}}));
  EXPECT_EQ(agg["cells"][3]["values"], (json{{"far_start", false}, {"n_step", 3}}));
  const json cell = CellOf(agg, {{"far_start", true}, {"n_step", 3}});
  EXPECT_EQ(cell["run_ids"], json::array({3, 4}));
  const json& s = cell["metrics"]["success_rate"];
  EXPECT_NEAR(s["mean"].get<double>(), 0.815, 1e-12);  // 0.81 and 0.82
  // sd of two values d apart is d / sqrt(2): 0.01 / sqrt(2); half-width 12.7062 * 0.005.
  EXPECT_NEAR(s["sd"].get<double>(), 0.01 / std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(s["hi"].get<double>(), 0.815 + 12.7062 * 0.005, 1e-9);
  EXPECT_NEAR(CellOf(agg, {{"far_start", false}, {"n_step", 1}})["metrics"]["success_rate"]["mean"]
                  .get<double>(),
              0.115, 1e-12);
}

TEST(SweepAggregateTest, AGridWithoutSeedsMakesEveryPointItsOwnCell) {
  const json grid = {{"far_start", {true, false}}};
  const json agg = SweepAggregate("train", grid,
                                  {TrainPoint({{"far_start", true}}, 1, "succeeded", 0.3),
                                   TrainPoint({{"far_start", false}}, 2, "succeeded", 0.6)});
  EXPECT_TRUE(agg["seed_axis"].is_null());
  ASSERT_EQ(agg["cells"].size(), 2u);
  for (const json& cell : agg["cells"]) {
    EXPECT_EQ(cell["n"], 1);
    EXPECT_EQ(cell["run_ids"].size(), 1u);
    EXPECT_TRUE(cell["metrics"]["success_rate"]["lo"].is_null());
  }
  EXPECT_DOUBLE_EQ(agg["cells"][1]["metrics"]["success_rate"]["mean"].get<double>(), 0.6);
}

TEST(SweepAggregateTest, EvaluationsAggregateEveryNumericRowFieldPerAgentAndNObs) {
  const auto row = [](const std::string& agent, int n_obs, double success, json nav) {
    return json{{"agent", agent},           {"n_obs", n_obs},
                {"episodes", 10},           {"success_rate", success},
                {"success_ci", {0.0, 1.0}},  // an interval of its own, not a figure to average
                {"nav_time_s", nav},        {"line_blocked", {{"episodes", 4}}}};
  };
  std::vector<AggregatePoint> points;
  const double art[] = {0.2, 0.4, 0.9};
  for (int seed = 1; seed <= 3; ++seed) {
    AggregatePoint p;
    p.values = {{"seed", seed}};
    p.run_id = 20 + seed;
    p.status = "succeeded";
    // Listed out of Table II's order; the DQN has no successful episode in seed 3.
    p.eval_rows = {row("ART-IQN", 12, 0.1, 1.0), row("ART-IQN", 6, art[seed - 1], 10.0 * seed),
                   row("DQN", 6, 0.1, seed == 3 ? json(nullptr) : json(4.0))};
    points.push_back(p);
  }
  const json agg = SweepAggregate("eval", {{"seed", {1, 2, 3}}}, points);
  EXPECT_EQ(agg["metrics"], json::array({"success_rate", "nav_time_s", "episodes"}));
  const json& rows = agg["cells"][0]["rows"];
  ASSERT_EQ(rows.size(), 3u);
  // Table II's order: the DQN before ART-IQN, each agent by n_obs.
  EXPECT_EQ(rows[0]["agent"], "DQN");
  EXPECT_EQ(rows[1]["agent"], "ART-IQN");
  EXPECT_EQ(rows[1]["n_obs"], 6);
  EXPECT_EQ(rows[2]["n_obs"], 12);
  const json& s = rows[1]["metrics"]["success_rate"];
  EXPECT_NEAR(s["mean"].get<double>(), 0.5, 1e-12);
  EXPECT_NEAR(s["hi"].get<double>() - 0.5, 0.8957, 1e-4);
  EXPECT_NEAR(rows[1]["metrics"]["nav_time_s"]["mean"].get<double>(), 20.0, 1e-12);
  const json& dqn_nav = rows[0]["metrics"]["nav_time_s"];
  EXPECT_EQ(dqn_nav["n"], 2);  // the null is left out
  EXPECT_DOUBLE_EQ(dqn_nav["mean"].get<double>(), 4.0);
  EXPECT_DOUBLE_EQ(dqn_nav["sd"].get<double>(), 0.0);
  EXPECT_EQ(rows[0]["metrics"]["episodes"]["n"], 3);
}

}  // namespace
}  // namespace server
