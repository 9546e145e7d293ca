// The learners against distributions whose answer is known: terminal transitions with a random
// reward r in {0, 2} (p = 1/2 each). The DQN must learn the mean 1. The IQN minimises the
// quantile *Huber* loss (kappa = 1), whose minimiser is not the plain quantile: for tau <= 1/2
// the expected loss 1/2 (1 - tau) q^2 / 2 + 1/2 tau ((2 - q) - 1/2) is stationary at
// (1 - tau) q = tau, so q*(tau) = tau / (1 - tau); by symmetry q*(tau) = 2 - (1 - tau) / tau above.
#include "engine/rl/learner.h"

#include <gtest/gtest.h>

#include "engine/rl/model.h"
#include "tests/engine/rl/tiny_config.h"

namespace engine {
namespace {

void FillTerminalCoinFlips(ReplayBuffer* replay, Rng* rng) {
  float obs[7] = {0.5f, -1.0f, 3.0f, 1.0f, 2.0f, 0.5f, 1.5f};
  for (int i = 0; i < replay->capacity(); ++i) {
    const float reward = rng->Uniform01() < 0.5 ? 0.0f : 2.0f;
    replay->Add(obs, 4, reward, obs, /*done=*/true, 0.99f);
  }
}

TEST(Learner, IqnFitsTheQuantilesOfATwoPointReturn) {
  TrainConfig c = TinyTrainConfig(3);
  c.batch_size = 32;
  c.n_taus = 16;
  c.n_target_taus = 16;
  c.adam.lr = 1e-3f;
  Rng rng(1);
  std::unique_ptr<Learner> learner = MakeLearner(c, &rng);
  ReplayBuffer replay(512);
  FillTerminalCoinFlips(&replay, &rng);
  ReplayBatch batch;
  for (int step = 0; step < 3000; ++step) {
    replay.Sample(c.batch_size, &rng, &batch);
    learner->Learn(batch, &rng);
  }
  PilotConfig pc;
  pc.k_policy = 4;
  Pilot pilot = learner->MakePilot(pc);
  Rng decide_rng(0);
  const Decision& d = pilot.Decide({0.5f, -1.0f, 3.0f, 1.0f, 2.0f, 0.5f, 1.5f}, &decide_rng);
  // RTV taus 1/16 .. 8/16 (q* = 0.067, 0.143, ..., 1.0).
  for (int i = 0; i < 8; ++i) {
    const float tau = d.taus[i];
    EXPECT_NEAR(d.quantiles[4 * 8 + i], tau / (1.0f - tau), 0.1f) << "tau " << tau;
  }
  // tau = 0.75: q* = 2 - 0.25 / 0.75 = 1.667.
  Matrix state(1, 7), taus(1, 1);
  state << 0.5f, -1.0f, 3.0f, 1.0f, 2.0f, 0.5f, 1.5f;
  taus << 0.75f;
  Model m;
  learner->ExportWeights(&m);
  IqnWorkspace ws;
  m.iqn.Forward(state, taus, &ws);
  EXPECT_NEAR(ws.quantiles(0, 4), 2.0f - 0.25f / 0.75f, 0.1f);
}

TEST(Learner, DqnFitsTheMeanOfATwoPointReturn) {
  TrainConfig c = TinyTrainConfig(3);
  c.algo = Algo::kDqn;
  c.batch_size = 32;
  c.adam.lr = 1e-3f;
  Rng rng(2);
  std::unique_ptr<Learner> learner = MakeLearner(c, &rng);
  ReplayBuffer replay(512);
  FillTerminalCoinFlips(&replay, &rng);
  ReplayBatch batch;
  for (int step = 0; step < 3000; ++step) {
    replay.Sample(c.batch_size, &rng, &batch);
    learner->Learn(batch, &rng);
  }
  Pilot pilot = learner->MakePilot(PilotConfig{});
  Rng decide_rng(0);
  EXPECT_NEAR(pilot.Decide({0.5f, -1.0f, 3.0f, 1.0f, 2.0f, 0.5f, 1.5f}, &decide_rng).q[4], 1.0f,
              0.15f);
}

TEST(Learner, BootstrapsThroughNonTerminalTransitions) {
  // s0 --(r = 0)--> s1 --(r = 1, terminal)-->: Q(s0) -> gamma * 1 for the action taken.
  TrainConfig c = TinyTrainConfig(5);
  c.batch_size = 32;
  c.gamma = 0.9f;
  c.adam.lr = 1e-3f;
  c.target_update_tau = 0.05f;
  for (TargetRule rule : {TargetRule::kArgmaxMean, TargetRule::kPerTauMax}) {
    c.target_rule = rule;
    Rng rng(3);
    std::unique_ptr<Learner> learner = MakeLearner(c, &rng);
    ReplayBuffer replay(64);
    float s0[7] = {0, -2, 4, 1, 1, 1, 1}, s1[7] = {0, 2, 1, 1, 1, 1, 1};
    for (int a = 0; a < 12; ++a) replay.Add(s1, a, 1.0f, s1, true, c.gamma);
    for (int i = 0; i < 12; ++i) replay.Add(s0, 2, 0.0f, s1, false, c.gamma);
    ReplayBatch batch;
    for (int step = 0; step < 4000; ++step) {
      replay.Sample(c.batch_size, &rng, &batch);
      learner->Learn(batch, &rng);
    }
    PilotConfig pc;
    pc.k_policy = 64;
    Pilot pilot = learner->MakePilot(pc);
    Rng decide_rng(1);
    const Decision& d = pilot.Decide({0, -2, 4, 1, 1, 1, 1}, &decide_rng);
    EXPECT_NEAR(d.q[2], 0.9f, 0.1f) << static_cast<int>(rule);
  }
}

// s0 --(a = 2, r = 0)--> s1, where action 0 ends with 0.5 for sure and action 1 with +2 or -0.8
// (p = 1/2: mean 0.6, CVaR_0.1 -0.8). With the best-mean target, Z(s0, 2) is 0.9 x the gamble; a
// transition whose episode acted at alpha = 0.1 bootstraps with the safe action instead, so
// Z(s0, 2) is 0.45 at every tau. Its lower quantile tells the two apart.
float LowQuantileOfS0(TargetRule rule, float s0_alpha) {
  TrainConfig c = TinyTrainConfig(7);
  c.batch_size = 32;
  c.gamma = 0.9f;
  c.adam.lr = 1e-3f;
  c.target_update_tau = 0.05f;
  c.target_rule = rule;
  Rng rng(11);
  std::unique_ptr<Learner> learner = MakeLearner(c, &rng);
  ReplayBuffer replay(256);
  float s0[7] = {0, -2, 4, 1, 1, 1, 1}, s1[7] = {0, 2, 1, 1, 1, 1, 1};
  for (int i = 0; i < 64; ++i) {
    replay.Add(s1, 0, 0.5f, s1, true, c.gamma);
    replay.Add(s1, 1, i % 2 == 0 ? 2.0f : -0.8f, s1, true, c.gamma);
    replay.Add(s0, 2, 0.0f, s1, false, c.gamma, s0_alpha);
  }
  ReplayBatch batch;
  for (int step = 0; step < 5000; ++step) {
    replay.Sample(c.batch_size, &rng, &batch);
    learner->Learn(batch, &rng);
  }
  Model m;
  learner->ExportWeights(&m);
  Matrix state(1, 7), taus(1, 1);
  state << 0, -2, 4, 1, 1, 1, 1;
  taus << 0.1f;
  IqnWorkspace ws;
  m.iqn.Forward(state, taus, &ws);
  return ws.quantiles(0, 2);
}

TEST(Learner, CvarAlphaTargetBootstrapsWithTheEpisodesOwnRiskLevel) {
  const float mean_rule = LowQuantileOfS0(TargetRule::kArgmaxMean, 0.1f);
  const float cvar_low = LowQuantileOfS0(TargetRule::kCvarAlpha, 0.1f);
  const float cvar_neutral = LowQuantileOfS0(TargetRule::kCvarAlpha, 1.0f);
  // The gamble's tau = 0.1 quantile is 0.9 x -0.8 = -0.72 (the Huber fit pulls it in a little).
  EXPECT_LT(mean_rule, 0.0f);
  EXPECT_LT(cvar_neutral, 0.0f);  // alpha = 1: the same action as the best mean
  EXPECT_NEAR(cvar_low, 0.45f, 0.1f);
}

// Linear splits every product by output rows, each block a one-thread Eigen product whose depth
// blocking depends only on the depth, so a learning step on two threads sums in the same order as
// on one: the same seed trains the same IQN whatever the thread count.
// Weights after three learning steps of `algo` on `threads`. A non-zero `first_share` fixes the
// first thread's share of every split (otherwise the balance adapts to the measured cores).
std::vector<float> TrainThreeSteps(Algo algo, int threads, double first_share) {
  TrainConfig c = TrainPresetReference();  // 256-row products of width 512: split on 2 threads
  c.algo = algo;
  c.threads = threads;
  Rng rng(4);
  std::unique_ptr<Learner> learner = MakeLearner(c, &rng);
  if (first_share > 0.0) {
    learner->balance() = CoreBalance(threads, /*adaptive=*/false);
    const double shares[2] = {first_share, 1.0 - first_share};
    EXPECT_TRUE(learner->balance().SetShares(shares));
  }
  ReplayBuffer replay(256);
  for (int i = 0; i < replay.capacity(); ++i) {
    float obs[7], next[7];
    for (int d = 0; d < 7; ++d) {
      obs[d] = static_cast<float>(rng.Uniform(-3, 3));
      next[d] = obs[d] + 0.1f;
    }
    replay.Add(obs, static_cast<int>(rng.UniformInt(0, 11)), rng.Uniform01f() - 0.5f, next,
               i % 20 == 0, 0.99f);
  }
  ReplayBatch batch;
  for (int step = 0; step < 3; ++step) {
    replay.Sample(c.batch_size, &rng, &batch);
    learner->Learn(batch, &rng);
  }
  std::vector<float> values;
  for (const ParamSpan& span : learner->OnlineParams())
    values.insert(values.end(), span.value, span.value + span.size);
  for (const ParamSpan& span : learner->TargetParams())
    values.insert(values.end(), span.value, span.value + span.size);
  return values;
}

size_t CountDiffering(const std::vector<float>& a, const std::vector<float>& b) {
  EXPECT_EQ(a.size(), b.size());
  size_t differing = 0;
  for (size_t i = 0; i < a.size() && i < b.size(); ++i) differing += a[i] != b[i] ? 1 : 0;
  return differing;
}

TEST(Learner, IqnStepIsIdenticalOnOneAndTwoThreads) {
  const std::vector<float> one = TrainThreeSteps(Algo::kIqn, 1, 0.0);
  EXPECT_EQ(CountDiffering(one, TrainThreeSteps(Algo::kIqn, 2, 0.0)), 0u)
      << "adaptive split, of " << one.size() << " parameters";
  // Splits as uneven as a slow core makes them, either way round.
  for (double first_share : {0.2, 0.7})
    EXPECT_EQ(CountDiffering(one, TrainThreeSteps(Algo::kIqn, 2, first_share)), 0u)
        << "first thread's share " << first_share;
}

// The DQN's 32-row dx products are too short to split and go to Eigen's own two-thread GEMM,
// whose sums do depend on the thread count; what holds is that the balance's splits change
// nothing.
TEST(Learner, DqnStepDoesNotDependOnHowTheThreadsSplitIt) {
  const std::vector<float> even = TrainThreeSteps(Algo::kDqn, 2, 0.5);
  EXPECT_EQ(CountDiffering(even, TrainThreeSteps(Algo::kDqn, 2, 0.0)), 0u) << "adaptive";
  EXPECT_EQ(CountDiffering(even, TrainThreeSteps(Algo::kDqn, 2, 0.3)), 0u) << "0.3";
}

}  // namespace
}  // namespace engine
