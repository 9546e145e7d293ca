#include "server/jobs/job_event.h"

#include <string>
#include <variant>
#include <vector>

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

namespace server {
namespace {

using engine::StatusCode;
using engine::StatusOr;
using job_protocol::EventType;
using nlohmann::json;

TEST(JobEventTest, EveryTypeNameReadsBackAsItsType) {
  for (EventType t : job_protocol::kAllEventTypes) {
    EXPECT_EQ(job_protocol::ParseEventType(job_protocol::EventTypeName(t)), t)
        << job_protocol::EventTypeName(t);
  }
  EXPECT_EQ(job_protocol::ParseEventType("log"), EventType::kUnknown);
  EXPECT_EQ(job_protocol::ParseEventType(""), EventType::kUnknown);
  EXPECT_EQ(job_protocol::ParseEventType("Episode"), EventType::kUnknown);
}

TEST(JobEventTest, AnUnknownTypeKeepsItsNameAndFeedsNoTable) {
  StatusOr<JobEvent> e = ParseJobEvent(R"({"type": "log", "text": "hello", "n": 3})");
  ASSERT_TRUE(e.ok()) << e.status().ToString();
  EXPECT_EQ(e->type, EventType::kUnknown);
  EXPECT_EQ(e->type_name, "log");
  EXPECT_EQ(e->data["text"], "hello");
  EXPECT_EQ(e->data["type"], "log");  // the data is the whole line
  EXPECT_TRUE(std::holds_alternative<std::monostate>(e->row));
}

TEST(JobEventTest, ATrainingEpisodeBecomesItsRowAndItsCurves) {
  StatusOr<JobEvent> e = ParseJobEvent(
      R"({"type": "episode", "episode": 4, "frames": 800, "return": -1.5, "outcome": "reached",
          "steps": 42, "alpha": 0.5, "ok": true, "note": "7", "none": null, "loss": 1.0,
          "nested": {"loss": 9}, "list": [3], "big": 18446744073709551615, "loss": 2.5})");
  ASSERT_TRUE(e.ok()) << e.status().ToString();
  EXPECT_EQ(e->type, EventType::kEpisode);
  const auto* row = std::get_if<TrainEpisodeRow>(&e->row);
  ASSERT_NE(row, nullptr);
  EXPECT_EQ(row->columns.episode, 4);
  EXPECT_EQ(row->columns.agent, "");
  EXPECT_EQ(row->columns.episode_return, -1.5);
  EXPECT_EQ(row->columns.outcome, "reached");
  EXPECT_EQ(row->columns.steps, 42);
  EXPECT_FALSE(row->columns.n_obs.has_value());
  EXPECT_FALSE(row->columns.nav_time_s.has_value());
  // Top-level numbers only, the episode (the step) left out; a repeated key keeps its last value.
  std::vector<std::pair<std::string, double>> curves;
  for (const MetricValue& m : row->metrics) curves.emplace_back(m.key, m.value);
  EXPECT_EQ(curves, (std::vector<std::pair<std::string, double>>{{"alpha", 0.5},
                                                                 {"big", 18446744073709551615.0},
                                                                 {"frames", 800.0},
                                                                 {"loss", 2.5},
                                                                 {"return", -1.5},
                                                                 {"steps", 42.0}}));
}

TEST(JobEventTest, AnEvaluationEpisodeIsKeyedByAgentObstaclesAndEpisode) {
  StatusOr<JobEvent> e = ParseJobEvent(
      R"({"type": "eval_episode", "agent": "ART-IQN", "n_obs": 6, "episode": 12,
          "return": 3.0, "nav_time_s": 12.5, "mean_alpha": 0.4, "mean_rtv": 0.01})");
  ASSERT_TRUE(e.ok()) << e.status().ToString();
  const auto* row = std::get_if<EvalEpisodeRow>(&e->row);
  ASSERT_NE(row, nullptr);
  EXPECT_EQ(row->columns.agent, "ART-IQN");
  EXPECT_EQ(row->columns.n_obs, 6);
  EXPECT_EQ(row->columns.episode, 12);
  EXPECT_EQ(row->columns.nav_time_s, 12.5);
  EXPECT_EQ(row->columns.mean_alpha, 0.4);
}

TEST(JobEventTest, HeldoutRatesBecomePrefixedPointsAtTheirEpisode) {
  StatusOr<JobEvent> e = ParseJobEvent(
      R"json({"type": "heldout", "episode": 7, "frames": 20000, "agent": "IQN(1.0)", "rows": [],
          "success_n6": 0.5, "collision_n6": 0.25, "timeout_n6": 0.25, "success_n12": null})json");
  ASSERT_TRUE(e.ok()) << e.status().ToString();
  const auto* row = std::get_if<MetricPointsRow>(&e->row);
  ASSERT_NE(row, nullptr);
  EXPECT_EQ(row->step, 7);
  std::vector<std::string> keys;
  for (const MetricValue& m : row->values) keys.push_back(m.key);
  EXPECT_EQ(keys, (std::vector<std::string>{"heldout_collision_n6", "heldout_success_n6",
                                            "heldout_timeout_n6"}));
}

TEST(JobEventTest, TrajectoriesAndTableRowsCarryTheirKeys) {
  StatusOr<JobEvent> training =
      ParseJobEvent(R"({"type": "trajectory", "episode": 3, "steps": []})");
  ASSERT_TRUE(training.ok()) << training.status().ToString();
  const auto* t = std::get_if<TrajectoryRow>(&training->row);
  ASSERT_NE(t, nullptr);
  EXPECT_EQ(t->episode, 3);
  EXPECT_FALSE(t->agent.has_value());

  StatusOr<JobEvent> eval = ParseJobEvent(
      R"({"type": "trajectory", "agent": "DQN", "n_obs": 2, "episode": 1, "steps": [{}]})");
  ASSERT_TRUE(eval.ok()) << eval.status().ToString();
  t = std::get_if<TrajectoryRow>(&eval->row);
  ASSERT_NE(t, nullptr);
  EXPECT_EQ(t->agent, "DQN");
  EXPECT_EQ(t->n_obs, 2);

  StatusOr<JobEvent> table =
      ParseJobEvent(R"({"type": "eval_row", "agent": "DQN", "n_obs": 12, "success": 0.1})");
  ASSERT_TRUE(table.ok()) << table.status().ToString();
  const auto* r = std::get_if<EvalTableRow>(&table->row);
  ASSERT_NE(r, nullptr);
  EXPECT_EQ(r->agent, "DQN");
  EXPECT_EQ(r->n_obs, 12);
}

TEST(JobEventTest, BadLinesAreRefusedNamingTheField) {
  struct Case {
    std::string line, field;
  };
  const std::vector<Case> cases = {
      {R"({"type": "episode", "episode": 2, )", "line"},  // truncated
      {"[1, 2]", "line"},
      {"5", "line"},
      {"", "line"},
      {R"({"type": "episode", "episode": 2} trailing)", "line"},
      {R"({"episode": 2})", "type"},
      {R"({"type": 3})", "type"},
      {R"({"type": ""})", "type"},
      {R"({"type": "episode", "return": 1.0})", "data.episode"},
      {R"({"type": "episode", "episode": null})", "data.episode"},
      {R"({"type": "episode", "episode": "two"})", "data.episode"},
      {R"({"type": "episode", "episode": 2.5})", "data.episode"},
      {R"({"type": "episode", "episode": 18446744073709551615})", "data.episode"},
      {R"({"type": "episode", "episode": 2, "return": "high"})", "data.return"},
      {R"({"type": "episode", "episode": 2, "outcome": 1})", "data.outcome"},
      {R"({"type": "eval_episode", "n_obs": 2, "episode": 1})", "data.agent"},
      {R"({"type": "eval_episode", "agent": "", "n_obs": 2, "episode": 1})", "data.agent"},
      {R"({"type": "eval_episode", "agent": "iqn", "episode": 1})", "data.n_obs"},
      {R"({"type": "eval_row", "agent": "iqn"})", "data.n_obs"},
      {R"({"type": "trajectory", "episode": 1, "steps": 5})", "data.steps"},
      {R"({"type": "trajectory", "episode": 1})", "data.steps"},
      {R"({"type": "trajectory", "agent": null, "n_obs": 2, "episode": 1, "steps": []})",
       "data.agent"},
      {R"({"type": "heldout", "success_n6": 1})", "data.episode"},
  };
  for (const Case& c : cases) {
    StatusOr<JobEvent> e = ParseJobEvent(c.line);
    ASSERT_FALSE(e.ok()) << c.line;
    EXPECT_EQ(e.status().code(), StatusCode::kInvalidArgument) << c.line;
    EXPECT_EQ(e.status().field(), c.field) << c.line << ": " << e.status().ToString();
  }
}

}  // namespace
}  // namespace server
