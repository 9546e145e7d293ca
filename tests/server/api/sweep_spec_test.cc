#include "server/api/sweep_spec.h"

#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "tests/testutil/status_asserts.h"

namespace server {
namespace {

using engine::StatusCode;
using engine::StatusOr;
using nlohmann::json;

StatusOr<SweepPlan> Plan(const json& body, size_t max_points = 64) {
  return PlanSweep(body.dump(), max_points);
}

TEST(SweepSpecTest, TheGridsProductIsOneValidatedJobPerPoint) {
  StatusOr<SweepPlan> plan =
      Plan({{"kind", "train"},
            {"name", "far"},
            {"base", {{"frames", 2000}, {"env", {{"dt_s", 0.1}}}}},
            {"grid", {{"seed", {1, 2, 3}}, {"env.safety_margin_m", {0.3, 0.5}}}}});
  ASSERT_OK(plan.status());
  EXPECT_EQ(plan->executor, "local");
  ASSERT_EQ(plan->points.size(), 6u);
  // Keys in order (env.safety_margin_m, then seed), the last one varying fastest.
  std::vector<std::pair<double, int>> order;
  for (const SweepPoint& p : plan->points) {
    order.emplace_back(p.values["env.safety_margin_m"].get<double>(), p.values["seed"].get<int>());
    const json& config = p.request.config;
    EXPECT_EQ(config["seed"], p.values["seed"]);
    EXPECT_EQ(config["env"]["safety_margin_m"], p.values["env.safety_margin_m"]);
    EXPECT_EQ(config["env"]["dt_s"], 0.1);  // the base's nested keys stay
    EXPECT_EQ(config["frames"], 2000);
    EXPECT_EQ(p.request.kind, "train");
  }
  EXPECT_EQ(order, (std::vector<std::pair<double, int>>{
                       {0.3, 1}, {0.3, 2}, {0.3, 3}, {0.5, 1}, {0.5, 2}, {0.5, 3}}));
  EXPECT_EQ(plan->points[0].request.name, "far env.safety_margin_m=0.3 seed=1");
}

TEST(SweepSpecTest, EveryRefusalNamesTheSweepsOwnField) {
  const json base = {{"frames", 2000}};
  struct Case {
    json body;
    std::string field;
  };
  const std::vector<Case> cases = {
      {{{"kind", "flight"}, {"grid", {{"seed", {1}}}}}, "kind"},
      {{{"grid", {{"seed", {1}}}}}, "kind"},
      {{{"kind", "train"}, {"grid", {{"seed", {1}}}}, {"executor", "cloud"}}, "executor"},
      {{{"kind", "train"}, {"grid", {{"seed", {1}}}}, {"extra", 1}}, "extra"},
      {{{"kind", "train"}, {"grid", {{"seed", {1}}}}, {"", 1}},
       "body"},  // found by sweep_spec_fuzz
      {{{"kind", "train"}, {"name", ""}, {"grid", {{"seed", {1}}}}}, "name"},
      {{{"kind", "train"}, {"base", 5}, {"grid", {{"seed", {1}}}}}, "base"},
      {{{"kind", "train"}}, "grid"},
      {{{"kind", "train"}, {"grid", json::object()}}, "grid"},
      {{{"kind", "train"}, {"grid", {{"seed", 1}}}}, "grid.seed"},
      {{{"kind", "train"}, {"grid", {{"seed", json::array()}}}}, "grid.seed"},
      {{{"kind", "train"}, {"grid", {{"seed", {1, 2, 1}}}}}, "grid.seed[2]"},
      {{{"kind", "train"}, {"grid", {{"Seed!", {1}}}}}, "grid.Seed!"},
      {{{"kind", "train"}, {"grid", {{"env..far_start", {true}}}}}, "grid.env..far_start"},
      // A key no config has, a value the config refuses, a bad base: named as the sweep's.
      {{{"kind", "train"}, {"base", base}, {"grid", {{"nope", {1, 2}}}}}, "grid.nope"},
      {{{"kind", "train"}, {"base", base}, {"grid", {{"seed", {1, -2}}}}}, "grid.seed[1]"},
      {{{"kind", "train"}, {"base", base}, {"grid", {{"env.safety_margin_m", {0.3, 20}}}}},
       "grid.env.safety_margin_m[1]"},
      {{{"kind", "train"}, {"base", base}, {"grid", {{"env.nope", {1}}}}}, "grid.env.nope"},
      {{{"kind", "train"}, {"base", {{"frames", -1}}}, {"grid", {{"seed", {1}}}}}, "base.frames"},
      {{{"kind", "train"}, {"base", {{"env", 3}}}, {"grid", {{"env.dt_s", {0.1}}}}},
       "grid.env.dt_s"},
      {{{"kind", "eval"}, {"base", json::object()}, {"grid", {{"seed", {1}}}}}, "base.iqn"},
  };
  for (const Case& c : cases) {
    StatusOr<SweepPlan> plan = Plan(c.body);
    ASSERT_FALSE(plan.ok()) << c.body.dump();
    EXPECT_EQ(plan.status().code(), StatusCode::kInvalidArgument) << c.body.dump();
    EXPECT_EQ(plan.status().field(), c.field) << c.body.dump() << ": " << plan.status().ToString();
  }
}

TEST(SweepSpecTest, AGridBeyondTheServersLimitIsRefusedBeforeItIsExpanded) {
  json seeds = json::array();
  for (int s = 0; s < 10; ++s) seeds.push_back(s);
  const json body = {{"kind", "train"}, {"grid", {{"seed", seeds}, {"frames", {1000, 2000}}}}};
  EXPECT_OK(Plan(body, 20).status());
  StatusOr<SweepPlan> over = Plan(body, 19);
  ASSERT_FALSE(over.ok());
  EXPECT_EQ(over.status().field(), "grid");
  EXPECT_NE(over.status().message().find("19"), std::string::npos) << over.status().ToString();
  // Axes whose product overflows size_t are refused, not wrapped around.
  json big = json::object();
  json many = json::array();
  for (int v = 1; v <= 1000; ++v) many.push_back(v);
  for (const char* key : {"seed", "frames", "batch_size", "n_taus", "k_policy", "hidden"}) {
    big[key] = many;
  }
  EXPECT_EQ(Plan({{"kind", "train"}, {"grid", big}}, kMaxSweepPoints).status().field(), "grid");
}

TEST(SweepSpecTest, SetAtPathMakesMissingObjectsAndRefusesScalars) {
  json config = {{"env", {{"a", 1}}}, {"frames", 3}};
  ASSERT_OK(SetAtPath("env.b", true, &config));
  ASSERT_OK(SetAtPath("net.hidden", 64, &config));
  EXPECT_EQ(config,
            (json{{"env", {{"a", 1}, {"b", true}}}, {"frames", 3}, {"net", {{"hidden", 64}}}}));
  EXPECT_EQ(SetAtPath("frames.x", 1, &config).field(), "grid.frames.x");
}

}  // namespace
}  // namespace server
