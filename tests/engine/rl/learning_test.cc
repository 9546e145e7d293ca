// A bounded real-learning check: a small IQN trained from scratch must learn an easy map (no
// obstacles, one goal at (0, 2.5) with the reference's 0.5 m radius, random clear training starts)
// to >= 90% success over 50 evaluation episodes, both from the fixed evaluation start and from
// 50 random starts it never trained on. Only real learning passes: an untrained or broken learner
// times out or collides (measured: 0% before training).
#include <cstdlib>

#include <gtest/gtest.h>

#include "engine/rl/evaluator.h"
#include "engine/rl/trainer.h"

namespace engine {
namespace {

TrainConfig EasyMapConfig(uint64_t seed) {
  TrainConfig c = TrainPresetPaper();
  c.env.goal_radius_m = 0.5f;
  c.env.goal_x_min_m = c.env.goal_x_max_m = 0.0f;
  c.env.goal_y_min_m = c.env.goal_y_max_m = 2.5f;
  c.env.stage1_max_obs = 0;
  c.env.stage2_min_obs = 0;
  c.env.stage2_max_obs = 0;
  c.env.train_start = StartRule::kRandomClear;
  c.env.start_clearance_m = 1.0f;
  c.net.hidden = 64;
  c.net.n_cos = 16;
  c.n_taus = 8;
  c.n_target_taus = 8;
  c.k_policy = 16;
  c.frames = 40000;
  c.epsilon_decay_fraction = 0.3f;
  c.epsilon_end = 0.05f;
  c.seed = seed;
  c.threads = 1;
  return c;  // lr stays at the paper's 2e-4
}

double SuccessFromRandomStarts(const TrainConfig& c, const Model& model, int episodes) {
  PilotConfig pc = DefaultPilotConfig(model.info);
  Pilot pilot(&model.iqn, pc);
  ScenarioSpec spec;  // training scenario: random clear start, the fixed goal
  spec.kind = ScenarioKind::kTraining;
  int successes = 0;
  for (int i = 0; i < episodes; ++i) {
    const uint64_t world_seed = DeriveSeed(777, 0, static_cast<uint64_t>(i));
    const EpisodeRecord r = RunEpisode(c.env, spec, world_seed, world_seed + 1, &pilot, false);
    successes += r.outcome == Outcome::kGoal ? 1 : 0;
  }
  return static_cast<double>(successes) / episodes;
}

TEST(Learning, SmallIqnLearnsAnEasyMap) {
  const TrainConfig c = EasyMapConfig(5);
  auto untrained = std::move(Trainer::Create(c).value());
  Model before = untrained->ExportModel();
  EXPECT_LT(SuccessFromRandomStarts(c, before, 20), 0.5);

  auto trainer = std::move(Trainer::Create(c).value());
  ASSERT_TRUE(trainer->Run({}).ok());
  Model model = trainer->ExportModel();

  EvalConfig eval;
  eval.env = c.env;
  eval.n_obs = {0};
  eval.episodes = 50;
  eval.seed = 4242;  // not the training seed
  PilotConfig pc = DefaultPilotConfig(model.info);
  pc.alpha = 1.0f;
  std::vector<AgentSpec> agents = {{"IQN(1.0)", AgentKind::kIqnFixed, &model, pc},
                                   {"ART-IQN", AgentKind::kArt, &model, pc}};
  StatusOr<EvalResult> r = RunEvaluation(eval, agents);
  ASSERT_TRUE(r.ok());
  for (const EvalRow& row : r->rows)
    EXPECT_GE(row.success_rate, 0.9) << row.agent << " return " << row.return_mean;
  EXPECT_GE(SuccessFromRandomStarts(c, model, 50), 0.9);
}

}  // namespace
}  // namespace engine
