// The reproduction report on two hand-made seeds: aggregation with the t interval, the paired
// comparison, the targets, and bad reports refused with the reason.
#include "lab/report/table2_report.h"

#include <gtest/gtest.h>

namespace report {
namespace {

using nlohmann::json;

// A report of one suite (seed 2022, n_obs 6, 5 environments) from per-agent outcomes.
json Report(const std::vector<std::pair<std::string, std::vector<std::string>>>& agents) {
  json rows = json::array(), per = json::object();
  for (const auto& [agent, outcomes] : agents) {
    double goal = 0, collision = 0, timeout = 0;
    json returns = json::array(), times = json::array();
    for (const std::string& o : outcomes) {
      goal += o == "goal";
      collision += o == "collision";
      timeout += o == "timeout";
      returns.push_back(o == "goal" ? 40.0 : -20.0);
      times.push_back(o == "goal" ? 8.0 : 0.0);
    }
    const double n = static_cast<double>(outcomes.size());
    rows.push_back({{"agent", agent},
                    {"n_obs", 6},
                    {"episodes", outcomes.size()},
                    {"success_rate", goal / n},
                    {"collision_rate", collision / n},
                    {"timeout_rate", timeout / n},
                    {"nav_time_s", goal > 0 ? json(8.0) : json()},
                    {"return_mean", (40.0 * goal - 20.0 * (n - goal)) / n},
                    {"return_sd", 1.0}});
    per[agent]["6"] = {{"outcome", outcomes}, {"return", returns}, {"nav_time_s", times}};
  }
  return {{"suite", "table2"},         {"seed", 2022}, {"episodes", 5},
          {"n_obs", json::array({6})}, {"rows", rows}, {"per_episode", per}};
}

Table2Input TwoSeeds() {
  Table2Input in;
  in.seed_reports.push_back(
      Report({{"IQN(1.0)", {"goal", "collision", "collision", "goal", "timeout"}},
              {"ART-IQN", {"goal", "goal", "collision", "goal", "goal"}}}));
  in.seed_reports.push_back(
      Report({{"IQN(1.0)", {"goal", "goal", "collision", "collision", "goal"}},
              {"ART-IQN", {"goal", "timeout", "goal", "collision", "goal"}}}));
  in.seed_labels = {"seed 1", "seed 2"};
  return in;
}

TEST(Table2Report, AggregatesOverSeedsWithTheStudentInterval) {
  engine::StatusOr<std::string> md = RenderTable2Markdown(TwoSeeds());
  ASSERT_TRUE(md.ok()) << md.status().ToString();
  // ART-IQN success 0.8 and 0.6: mean 0.70, half width 12.7062 * 0.141421 / sqrt(2) = 1.2706.
  EXPECT_NE(md->find("| ART-IQN | 0.70 [-0.57, 1.97] | 0.77 |"), std::string::npos) << *md;
  // IQN(1.0) collision 0.4 and 0.4: no spread; the paper's is 0.30.
  EXPECT_NE(md->find("| IQN(1.0) | 0.40 [0.40, 0.40] | 0.30 |"), std::string::npos) << *md;
}

TEST(Table2Report, PairsTheSameEnvironmentsPooledOverSeeds) {
  engine::StatusOr<std::string> md = RenderTable2Markdown(TwoSeeds());
  ASSERT_TRUE(md.ok());
  // 10 pairs: ART-IQN 7/10, IQN(1.0) 5/10; ART alone solves 3, IQN alone 1: p = 2 * 5 / 16.
  // d has sum of squares 4: variance (0.4 - 0.04) * 10 / 9 = 0.4, se 0.2, half 0.392.
  EXPECT_NE(md->find("| IQN(1.0) | 6 | 10 | 0.700 | 0.500 | +0.200 [-0.192, +0.592] | 3 | 1 | "
                     "0.625 |"),
            std::string::npos)
      << *md;
}

TEST(Table2Report, MarksTheTargets) {
  engine::StatusOr<std::string> md = RenderTable2Markdown(TwoSeeds());
  ASSERT_TRUE(md.ok());
  EXPECT_NE(md->find("n_obs 6: success 0.700 (target >= 0.85: NOT met), collision 0.200 (paper "
                     "0.17: NOT met); at least as good as every fixed alpha: met"),
            std::string::npos)
      << *md;
}

TEST(Table2Report, RefusesReportsWithoutEpisodesOrOfAnotherSuite) {
  Table2Input in = TwoSeeds();
  in.seed_reports[1].erase("per_episode");
  engine::StatusOr<std::string> md = RenderTable2Markdown(in);
  ASSERT_FALSE(md.ok());
  EXPECT_EQ(md.status().field(), "eval");
  EXPECT_NE(md.status().message().find("--with-episodes"), std::string::npos);

  in = TwoSeeds();
  in.seed_reports[1]["seed"] = 7;
  md = RenderTable2Markdown(in);
  ASSERT_FALSE(md.ok());
  EXPECT_NE(md.status().message().find("another suite"), std::string::npos);

  in = TwoSeeds();
  in.seed_reports[0]["per_episode"]["ART-IQN"]["6"]["outcome"].erase(0);
  md = RenderTable2Markdown(in);
  ASSERT_FALSE(md.ok());
  EXPECT_NE(md.status().message().find("lacks the episodes of ART-IQN"), std::string::npos);

  in = TwoSeeds();
  in.seed_reports[0]["n_obs"] = "six";  // wrong type: an error, not an exception
  md = RenderTable2Markdown(in);
  ASSERT_FALSE(md.ok());
  EXPECT_NE(md.status().message().find("malformed report"), std::string::npos);

  EXPECT_FALSE(RenderTable2Markdown(Table2Input{}).ok());
}

}  // namespace
}  // namespace report
