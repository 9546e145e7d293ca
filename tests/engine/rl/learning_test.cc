// A bounded real-learning check: a small IQN trained from scratch must learn the easy task
// (no obstacles, the reference's 0.5 m goal radius) to >= 90% success on 50 fresh evaluation
// episodes. This exercises the whole loop (acting, replay, loss, gradients, Adam, target net)
// on something that only works if learning really happens.
#include <gtest/gtest.h>

#include "engine/rl/evaluator.h"
#include "engine/rl/trainer.h"

namespace engine {
namespace {

TEST(Learning, SmallIqnLearnsTheEmptyArena) {
  TrainConfig c = TrainPresetPaper();
  c.env.goal_radius_m = 0.5f;
  c.env.stage1_max_obs = 0;
  c.env.stage2_min_obs = 0;
  c.env.stage2_max_obs = 0;
  c.net.hidden = 64;
  c.net.n_cos = 16;
  c.n_taus = 8;
  c.n_target_taus = 8;
  c.k_policy = 16;
  c.frames = 12000;
  c.adam.lr = 1e-3f;
  c.epsilon_decay_fraction = 0.3f;
  c.epsilon_end = 0.05f;
  c.seed = 5;
  c.threads = 1;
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
  std::vector<AgentSpec> agents = {{"IQN(1.0)", AgentKind::kIqnFixed, &model, pc}};
  StatusOr<EvalResult> r = RunEvaluation(eval, agents);
  ASSERT_TRUE(r.ok());
  EXPECT_GE(r->rows[0].success_rate, 0.9) << "return " << r->rows[0].return_mean;
}

}  // namespace
}  // namespace engine
