#include "engine/rl/config_json.h"

#include <gtest/gtest.h>

namespace engine {
namespace {

TEST(TrainConfigJson, PresetThenOverrides) {
  StatusOr<TrainConfig> c = TrainConfigFromJson(
      R"({"preset": "reference", "frames": 5000, "seed": 3, "env": {"horizon_steps": 300}})");
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  EXPECT_EQ(c->preset, "reference");
  EXPECT_EQ(c->frames, 5000);
  EXPECT_EQ(c->seed, 3u);
  EXPECT_EQ(c->n_taus, 8);  // from the reference preset
  EXPECT_EQ(c->env.horizon_steps, 300);
  EXPECT_FLOAT_EQ(c->env.goal_radius_m, 0.5f);
}

TEST(TrainConfigJson, RoundTripIsExact) {
  TrainConfig a = TrainPresetReference();
  a.adam.lr = 3.3e-4f;
  a.env.laser_noise_sd_m = 0.0137f;
  a.target_rule = TargetRule::kArgmaxMean;
  a.balance_threads = false;
  a.shaping_per_m = 0.7f;
  a.n_step = 3;
  a.far_start = true;
  a.far_start_step = 0.05f;
  a.heldout_seed = 77;
  StatusOr<TrainConfig> b = TrainConfigFromJson(TrainConfigToJson(a));
  ASSERT_TRUE(b.ok()) << b.status().ToString();
  EXPECT_EQ(TrainConfigToJson(*b), TrainConfigToJson(a));
  EXPECT_EQ(b->adam.lr, a.adam.lr);
  EXPECT_EQ(b->env.laser_noise_sd_m, a.env.laser_noise_sd_m);
  EXPECT_EQ(b->target_rule, TargetRule::kArgmaxMean);
  EXPECT_FALSE(b->balance_threads);
  EXPECT_EQ(b->shaping_per_m, 0.7f);
  EXPECT_EQ(b->n_step, 3);
  EXPECT_TRUE(b->far_start);
  EXPECT_EQ(b->far_start_step, 0.05f);
  EXPECT_EQ(b->heldout_seed, 77u);
}

TEST(TrainConfigJson, LabPresetTrainsTheReferenceTaskDifferently) {
  StatusOr<TrainConfig> lab = TrainConfigFromJson(R"({"preset": "lab", "seed": 2})");
  ASSERT_TRUE(lab.ok()) << lab.status().ToString();
  const TrainConfig ref = TrainPresetReference();
  // The same task: every environment key (arena, goal radius, time limit, evaluation start) as
  // the reference's, so the two Table IIs compare row by row.
  EXPECT_EQ(EnvConfigToJson(lab->env), EnvConfigToJson(ref.env));
  EXPECT_EQ(lab->preset, "lab");
  EXPECT_EQ(lab->learn_every_steps, 5);
  EXPECT_EQ(lab->n_step, 3);
  EXPECT_EQ(lab->obs_history, 2);
  EXPECT_EQ(lab->max_episodes, 0);
  EXPECT_EQ(lab->n_taus, ref.n_taus);
  EXPECT_EQ(lab->target_rule, ref.target_rule);
  StatusOr<TrainConfig> again = TrainConfigFromJson(TrainConfigToJson(*lab));
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(TrainConfigToJson(*again), TrainConfigToJson(*lab));
  StatusOr<TrainConfig> bad = TrainConfigFromJson(R"({"preset": "labs"})");
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().field(), "preset");
}

TEST(TrainConfigJson, CvarAlphaTargetRuleRoundTrips) {
  StatusOr<TrainConfig> c =
      TrainConfigFromJson(R"({"preset": "lab", "target_rule": "cvar_alpha"})");
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  EXPECT_EQ(c->target_rule, TargetRule::kCvarAlpha);
  EXPECT_NE(TrainConfigToJson(*c).find("\"cvar_alpha\""), std::string::npos);
}

struct BadCase {
  const char* json;
  const char* field;
};

TEST(TrainConfigJson, BadInputNamesTheField) {
  const BadCase cases[] = {
      {R"({"frames": -5})", "frames"},
      {R"({"frames": 1.5})", "frames"},
      {R"({"frames": "many"})", "frames"},
      {R"({"framez": 10})", "framez"},
      {R"({"preset": "fast"})", "preset"},
      {R"({"gamma": 2})", "gamma"},
      {R"({"env": {"dt_s": 0}})", "env.dt_s"},
      {R"({"env": {"colour": 1}})", "env.colour"},
      {R"({"env": {"train_fixed_start_share": 1.5}})", "env.train_fixed_start_share"},
      {R"({"env": 3})", "env"},
      {R"({"loss_norm": "l2"})", "loss_norm"},
      {R"({"cvar_training": 1})", "cvar_training"},
      {R"({"balance_threads": "yes"})", "balance_threads"},
      {R"({"shaping_per_m": -1})", "shaping_per_m"},
      {R"({"n_step": 0})", "n_step"},
      {R"({"n_step": 2.5})", "n_step"},
      {R"({"far_start": "on"})", "far_start"},
      {R"({"far_start_success": 1.2})", "far_start_success"},
      {R"({"far_start_step": 0})", "far_start_step"},
      {R"({"far_start_window": 0})", "far_start_window"},
      {R"({"obs_history": 0})", "obs_history"},
      {R"({"obs_history": 9})", "obs_history"},
      {R"({"heldout_seed": 2022})", "heldout_seed"},
      {R"({"heldout_episodes": 0})", "heldout_episodes"},
      {R"({"heldout_every_frames": -1})", "heldout_every_frames"},
      {R"({"epsilon_start": 0.1, "epsilon_end": 0.5})", "epsilon_end"},
      {R"([1, 2])", "config"},
      {R"({"frames": )", "config"},
  };
  for (const BadCase& c : cases) {
    StatusOr<TrainConfig> r = TrainConfigFromJson(c.json);
    ASSERT_FALSE(r.ok()) << c.json;
    EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument) << c.json;
    EXPECT_EQ(r.status().field(), c.field) << c.json << " -> " << r.status().ToString();
    EXPECT_FALSE(r.status().message().empty());
  }
}

TEST(TrainConfigJson, ApplyOnTopRefusesPresetChange) {
  TrainConfig c = TrainPresetPaper();
  EXPECT_TRUE(ApplyTrainConfigJson(R"({"k_policy": 32})", &c).ok());
  EXPECT_EQ(c.k_policy, 32);
  Status s = ApplyTrainConfigJson(R"({"preset": "reference"})", &c);
  EXPECT_EQ(s.field(), "preset");
}

}  // namespace
}  // namespace engine
