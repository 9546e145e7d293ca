// EWAF tuning: the ranking rule on hand-made scores, and the grid evaluation on a tiny net
// (shape, pooling, determinism, bad input).
#include "engine/rl/ewaf_tuning.h"

#include <gtest/gtest.h>

#include "tests/engine/rl/tiny_config.h"

namespace engine {
namespace {

EwafScore Score(float eta, float b, double success, double collision) {
  EwafScore s;
  s.eta = eta;
  s.b = b;
  s.success_rate = success;
  s.collision_rate = collision;
  return s;
}

TEST(PickBestEwaf, HighestSuccessWins) {
  EXPECT_EQ(PickBestEwaf(
                {Score(0.5f, 9, 0.70, 0.1), Score(2.0f, 9, 0.75, 0.2), Score(0.1f, 4, 0.72, 0.0)}),
            1u);
}

TEST(PickBestEwaf, TiesGoToFewerCollisionsThenToThePapersSetting) {
  EXPECT_EQ(PickBestEwaf({Score(0.5f, 9, 0.70, 0.2), Score(2.0f, 9, 0.70, 0.1)}), 1u);
  // Same success and collisions: eta 0.5 / b 9 is the paper's; 1.0 / 9 is nearer it than 4 / 19.
  EXPECT_EQ(PickBestEwaf({Score(4.0f, 19, 0.7, 0.1), Score(0.5f, 9, 0.7, 0.1)}), 1u);
  EXPECT_EQ(PickBestEwaf({Score(4.0f, 19, 0.7, 0.1), Score(1.0f, 9, 0.7, 0.1)}), 1u);
  // With the reference's default eta = 2, eta 4 / b 9 is the nearer one.
  EXPECT_EQ(PickBestEwaf({Score(0.5f, 9, 0.7, 0.1), Score(4.0f, 9, 0.7, 0.1)}, 2.0f, 9.0f), 1u);
}

EwafTuningConfig SmallGrid() {
  EwafTuningConfig c;
  c.eval.n_obs = {2, 6};
  c.eval.episodes = 4;
  c.eval.seed = 7;
  c.eval.threads = 2;
  c.etas = {0.5f, 2.0f};
  c.bs = {4.0f, 9.0f, 19.0f};
  return c;
}

TEST(EwafChoiceHelps, OnlyMoreSuccessOnTheCheckSuiteAdoptsTheChoice) {
  EXPECT_TRUE(EwafChoiceHelps(Score(0.1f, 9, 0.60, 0.3), Score(2.0f, 9, 0.53, 0.2)));
  EXPECT_FALSE(EwafChoiceHelps(Score(0.1f, 9, 0.53, 0.1), Score(2.0f, 9, 0.53, 0.2)));  // a tie
  EXPECT_FALSE(EwafChoiceHelps(Score(0.1f, 9, 0.50, 0.1), Score(2.0f, 9, 0.53, 0.2)));
  // The default winning its own grid is no change, whatever the numbers say.
  EXPECT_FALSE(EwafChoiceHelps(Score(2.0f, 9, 0.60, 0.2), Score(2.0f, 9, 0.50, 0.2)));
}

TEST(ScoreEwafGrid, OneScorePerCandidatePooledOverModelsAndSets) {
  const Model a = TinyModel(Algo::kIqn, 1), b = TinyModel(Algo::kIqn, 2);
  StatusOr<std::vector<EwafScore>> scores = ScoreEwafGrid(SmallGrid(), {&a, &b}, SmallPilot());
  ASSERT_TRUE(scores.ok()) << scores.status().ToString();
  ASSERT_EQ(scores->size(), 6u);
  EXPECT_FLOAT_EQ((*scores)[0].eta, 0.5f);
  EXPECT_FLOAT_EQ((*scores)[0].b, 4.0f);
  EXPECT_FLOAT_EQ((*scores)[5].eta, 2.0f);
  EXPECT_FLOAT_EQ((*scores)[5].b, 19.0f);
  for (const EwafScore& s : *scores) {
    EXPECT_EQ(s.episodes, 2 * 2 * 4);  // models x n_obs x episodes
    ASSERT_EQ(s.success_by_model.size(), 2u);
    EXPECT_NEAR(s.success_rate, (s.success_by_model[0] + s.success_by_model[1]) / 2, 1e-12);
    EXPECT_LE(s.success_rate + s.collision_rate + s.timeout_rate, 1.0 + 1e-12);
  }
}

TEST(ScoreEwafGrid, SameSeedSameScoresOnAnyThreadCount) {
  const Model a = TinyModel(Algo::kIqn, 3);
  EwafTuningConfig one = SmallGrid();
  one.eval.threads = 1;
  StatusOr<std::vector<EwafScore>> x = ScoreEwafGrid(SmallGrid(), {&a}, SmallPilot());
  StatusOr<std::vector<EwafScore>> y = ScoreEwafGrid(one, {&a}, SmallPilot());
  ASSERT_TRUE(x.ok() && y.ok());
  for (size_t i = 0; i < x->size(); ++i) {
    EXPECT_EQ((*x)[i].success_rate, (*y)[i].success_rate);
    EXPECT_EQ((*x)[i].collision_rate, (*y)[i].collision_rate);
  }
}

TEST(ScoreEwafGrid, BadInputNamesTheField) {
  const Model a = TinyModel(Algo::kIqn, 1);
  Model dqn;
  dqn.info.algo = Algo::kDqn;
  EwafTuningConfig c = SmallGrid();
  EXPECT_EQ(ScoreEwafGrid(c, {}, SmallPilot()).status().field(), "models");
  EXPECT_EQ(ScoreEwafGrid(c, {&dqn}, SmallPilot()).status().field(), "models");
  c.etas = {-1.0f};
  EXPECT_EQ(ScoreEwafGrid(c, {&a}, SmallPilot()).status().field(), "etas");
  c = SmallGrid();
  c.bs = {0.0f};
  EXPECT_EQ(ScoreEwafGrid(c, {&a}, SmallPilot()).status().field(), "bs");
}

}  // namespace
}  // namespace engine
