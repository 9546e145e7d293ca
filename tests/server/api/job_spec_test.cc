#include "server/api/job_spec.h"

#include <gtest/gtest.h>

#include "server/api/report.h"

namespace server {
namespace {

TEST(JobSpec, TrainConfigIsResolvedAgainstItsPreset) {
  engine::StatusOr<JobRequest> r = ParseJobRequest(
      R"({"kind": "train", "name": "a", "config": {"preset": "reference", "frames": 5000, "seed": 3}})");
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->config["preset"], "reference");
  EXPECT_EQ(r->config["frames"], 5000);
  EXPECT_EQ(r->config["n_taus"], 8);  // explicit in the stored config
  EXPECT_EQ(r->config["env"]["goal_radius_m"], 0.5);
}

TEST(JobSpec, EvalNamesModelsByRunOrFile) {
  engine::StatusOr<JobRequest> r = ParseJobRequest(
      R"({"kind": "eval", "config": {"iqn": 4, "dqn": "models/dqn-s1.model", "n_obs": [6]}})");
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->iqn.run_id, 4);
  EXPECT_EQ(r->dqn.file, "models/dqn-s1.model");
  EXPECT_EQ(r->config["episodes"], 100);
  const nlohmann::json worker = EvalWorkerConfig(*r, "/tmp/i.model", "/tmp/d.model");
  EXPECT_EQ(worker["iqn_model"], "/tmp/i.model");
  EXPECT_EQ(worker["n_obs"], nlohmann::json::array({6}));
  EXPECT_EQ(worker["threads"], 2);  // the suite's default, as the worker reads it

  // Every suite key the API accepts reaches the worker: none is accepted and then dropped.
  engine::StatusOr<JobRequest> one = ParseJobRequest(
      R"({"kind": "eval", "config": {"iqn": 4, "n_obs": [6], "threads": 1, "eta": 2}})");
  ASSERT_TRUE(one.ok()) << one.status().ToString();
  const nlohmann::json one_worker = EvalWorkerConfig(*one, "/tmp/i.model", "");
  EXPECT_EQ(one_worker["threads"], 1);
  EXPECT_EQ(one_worker["eta"], 2);
}

TEST(JobSpec, AnEvalOnAFixedMapHasOneSetAtItsObstacleCount) {
  engine::StatusOr<JobRequest> r = ParseJobRequest(R"({"kind": "eval", "config": {"iqn": 4,
      "scenario": "alley", "map": {"start": [0, -3], "goal": [0, 3], "obstacles": [
      {"type": "rect", "center": [1, 0], "size": [1, 1]},
      {"type": "rect", "center": [-1, 0], "size": [1, 1]}]},
      "thresholds": [{"agent": "ART-IQN", "n_obs": 2, "metric": "success_rate", "min": 0.1}]}})");
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->config["n_obs"], nlohmann::json::array({2}));
  EXPECT_EQ(r->config["scenario"], "alley");
  const nlohmann::json worker = EvalWorkerConfig(*r, "/tmp/i.model", "");
  EXPECT_EQ(worker["map"]["obstacles"].size(), 2u);
  EXPECT_FALSE(worker.contains("scenario"));  // a label of the run, not a worker setting

  struct Bad {
    const char* config;
    const char* field;
  };
  for (const Bad& b : {
           Bad{R"({"iqn": 4, "map": {"start": [0, -3], "goal": [0, 3], "obstacles": []},
               "n_obs": [2]})",
               "config.n_obs"},
           Bad{R"({"iqn": 4, "map": {"start": [0, -3], "goal": [0, 3], "obstacles": [
               {"type": "rect", "center": [1, 0], "size": [1, -1]}]}})",
               "config.map.obstacles[0].size"},
           Bad{R"({"iqn": 4, "map": [1]})", "config.map"},
           Bad{R"({"iqn": 4, "scenario": "alley"})", "config.scenario"},
           // A rule at an n_obs the map does not have judges no row.
           Bad{R"({"iqn": 4, "map": {"start": [0, -3], "goal": [0, 3], "obstacles": []},
               "thresholds": [{"agent": "ART-IQN", "n_obs": 6, "metric": "success_rate",
               "min": 0.1}]})",
               "config.thresholds[0].n_obs"},
       }) {
    engine::StatusOr<JobRequest> bad =
        ParseJobRequest(std::string(R"({"kind": "eval", "config": )") + b.config + "}");
    ASSERT_FALSE(bad.ok()) << b.config;
    EXPECT_EQ(bad.status().field(), b.field) << bad.status().ToString();
  }
}

// A pass rule must judge a row the evaluation will have.
TEST(JobSpec, RulesOnRowsTheEvaluationLacksAreRefused) {
  struct Case {
    const char* rule;
    const char* field;
    const char* says;
  };
  const Case cases[] = {
      {R"({"agent": "ART-IQN", "n_obs": 6, "metric": "success_rate", "min": 0.5})",
       "config.thresholds[0].n_obs", "6 is not evaluated here (n_obs: 2)"},
      {R"({"agent": "DQN", "n_obs": 2, "metric": "success_rate", "min": 0.5})",
       "config.thresholds[0].agent", "\"DQN\" is not evaluated here"},
      {R"j({"agent": "IQN(0.3)", "n_obs": 2, "metric": "success_rate", "min": 0.5})j",
       "config.thresholds[0].agent", "IQN(0.1), IQN(0.25)"},
      {R"({"agent": "ART-IQN", "metric": "success_rate", "min": 0.5})",
       "config.thresholds[0].n_obs", "is required"},
  };
  for (const Case& c : cases) {
    const std::string body =
        std::string(R"({"kind": "eval", "config": {"iqn": 4, "n_obs": [2], "thresholds": [)") +
        c.rule + "]}}";
    engine::StatusOr<JobRequest> r = ParseJobRequest(body);
    ASSERT_FALSE(r.ok()) << c.rule;
    EXPECT_EQ(r.status().field(), c.field) << c.rule;
    EXPECT_NE(r.status().message().find(c.says), std::string::npos) << r.status().message();
  }
  // The same rules on rows that exist are accepted (Oracle and Reactive are always flown).
  engine::StatusOr<JobRequest> ok = ParseJobRequest(
      R"({"kind": "eval", "config": {"iqn": 4, "dqn": 5, "n_obs": [2, 6], "thresholds": [
          {"agent": "ART-IQN", "n_obs": 6, "metric": "success_rate", "min": 0.5},
          {"agent": "DQN", "n_obs": 2, "metric": "collision_rate", "max": 0.5},
          {"agent": "Reactive", "n_obs": 2, "metric": "success_rate", "min": 0.1}]}})");
  ASSERT_TRUE(ok.ok()) << ok.status().ToString();
  EXPECT_EQ(ok->thresholds.size(), 3u);
}

TEST(Report, ThresholdsAreJudgedOnTheConfidenceBound) {
  const std::vector<nlohmann::json> rows = {{{"agent", "ART-IQN"},
                                             {"n_obs", 6},
                                             {"success_rate", 0.85},
                                             {"success_ci", {0.77, 0.91}},
                                             {"collision_rate", 0.1},
                                             {"collision_ci", {0.05, 0.17}}}};
  Threshold min_ok{"ART-IQN", 6, "success_rate", true, 0.75};
  Threshold min_fails{"ART-IQN", 6, "success_rate", true, 0.80};  // rate 0.85 but lower bound 0.77
  Threshold max_fails{"ART-IQN", 6, "collision_rate", false, 0.15};  // rate 0.10, upper bound 0.17
  Threshold missing{"DQN", 6, "success_rate", true, 0.1};
  EXPECT_TRUE(JudgeThreshold(min_ok, rows)["pass"].get<bool>());
  EXPECT_FALSE(JudgeThreshold(min_fails, rows)["pass"].get<bool>());
  EXPECT_DOUBLE_EQ(JudgeThreshold(min_fails, rows)["judged_on"].get<double>(), 0.77);
  EXPECT_FALSE(JudgeThreshold(max_fails, rows)["pass"].get<bool>());
  EXPECT_FALSE(JudgeThreshold(missing, rows)["pass"].get<bool>());
}

}  // namespace
}  // namespace server
