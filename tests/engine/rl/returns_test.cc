#include "engine/rl/returns.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

namespace engine {
namespace {

// Potential-based shaping telescopes: along any episode that ends in a terminal state, the
// discounted sum of F = shaped - unshaped is c d_g(s_0), whatever the path.
TEST(Shaping, TelescopesToThePotentialOfTheStart) {
  const float gamma = 0.9f, c = 2.0f;
  for (const std::vector<float>& d :
       {std::vector<float>{5.0f, 4.5f, 4.8f, 3.0f, 0.4f}, std::vector<float>{2.0f, 2.0f, 2.5f}}) {
    double sum_f = 0.0, discount = 1.0;
    for (size_t t = 0; t + 1 < d.size(); ++t) {
      const bool terminal = t + 2 == d.size();
      const float f = ShapedReward(0.0f, gamma, c, d[t], d[t + 1], terminal);
      sum_f += discount * static_cast<double>(f);
      discount *= static_cast<double>(gamma);
    }
    EXPECT_NEAR(sum_f, c * d[0], 1e-5);
  }
}

TEST(Shaping, HandComputedSteps) {
  // gamma 0.99, c 1: from 5 m to 4.9 m: -0.1 + (0.99 * -4.9 + 5) = -0.1 + 0.149 = 0.049.
  EXPECT_NEAR(ShapedReward(-0.1f, 0.99f, 1.0f, 5.0f, 4.9f, false), 0.049f, 1e-6);
  // Into a terminal state the potential is 0: 50 + (0 + 0.3) = 50.3.
  EXPECT_NEAR(ShapedReward(50.0f, 0.99f, 1.0f, 0.3f, 0.25f, true), 50.3f, 1e-5);
  // Coefficient 0 changes nothing.
  EXPECT_EQ(ShapedReward(-25.0f, 0.99f, 0.0f, 1.0f, 2.0f, false), -25.0f);
}

// Steps of one episode: obs[0] holds the step index so stored transitions can be told apart.
struct Stored {
  float first, next_first, reward, discount, not_done;
};

std::vector<Stored> Drain(const ReplayBuffer& replay) {
  // Sampling with replacement many times sees every stored transition.
  std::vector<Stored> out;
  ReplayBatch batch;
  Rng rng(1);
  std::vector<bool> seen(64, false);
  for (int k = 0; k < 200; ++k) {
    replay.Sample(1, &rng, &batch);
    const int i = static_cast<int>(batch.states(0, 0));
    if (seen[i]) continue;
    seen[i] = true;
    out.push_back({batch.states(0, 0), batch.next_states(0, 0), batch.rewards[0], batch.discount[0],
                   batch.not_done[0]});
  }
  std::sort(out.begin(), out.end(),
            [](const Stored& a, const Stored& b) { return a.first < b.first; });
  return out;
}

void PlayEpisode(NStepAccumulator* acc, const std::vector<float>& rewards, bool terminal,
                 ReplayBuffer* replay) {
  for (size_t t = 0; t < rewards.size(); ++t) {
    float obs[7] = {static_cast<float>(t)}, next[7] = {static_cast<float>(t + 1)};
    const bool end = t + 1 == rewards.size();
    acc->Add(obs, 0, rewards[t], next, end && terminal, end, replay);
  }
}

TEST(NStep, ThreeStepReturnsStopAtTheEpisodeEnd) {
  const float g = 0.5f;
  NStepAccumulator acc(3, g, 7);
  ReplayBuffer replay(64);
  PlayEpisode(&acc, {1, 2, 4, 8, 16}, /*terminal=*/true, &replay);
  EXPECT_EQ(acc.pending(), 0);
  ASSERT_EQ(replay.size(), 5);
  const std::vector<Stored> s = Drain(replay);
  ASSERT_EQ(s.size(), 5u);
  // t = 0: 1 + 0.5 * 2 + 0.25 * 4 = 3, bootstraps from s_3 with 0.125.
  EXPECT_FLOAT_EQ(s[0].reward, 3.0f);
  EXPECT_EQ(s[0].next_first, 3.0f);
  EXPECT_FLOAT_EQ(s[0].discount, 0.125f);
  EXPECT_EQ(s[0].not_done, 1.0f);
  // t = 2: 4 + 4 + 4 = 12 reaches the terminal s_5: masked.
  EXPECT_FLOAT_EQ(s[2].reward, 12.0f);
  EXPECT_EQ(s[2].next_first, 5.0f);
  EXPECT_EQ(s[2].not_done, 0.0f);
  // t = 3: only two steps were left: 8 + 8 = 16, discount 0.25, next = the last state.
  EXPECT_FLOAT_EQ(s[3].reward, 16.0f);
  EXPECT_FLOAT_EQ(s[3].discount, 0.25f);
  EXPECT_EQ(s[3].next_first, 5.0f);
  // t = 4: one step: its own reward.
  EXPECT_FLOAT_EQ(s[4].reward, 16.0f);
  EXPECT_FLOAT_EQ(s[4].discount, 0.5f);
}

TEST(NStep, NeverCrossesIntoTheNextEpisode) {
  NStepAccumulator acc(4, 0.9f, 7);
  ReplayBuffer replay(64);
  PlayEpisode(&acc, {1, 1}, /*terminal=*/false, &replay);  // a timeout bootstrapped through
  const std::vector<Stored> first = Drain(replay);
  ASSERT_EQ(first.size(), 2u);
  EXPECT_EQ(first[0].next_first, 2.0f);
  EXPECT_EQ(first[0].not_done, 1.0f);  // the episode ended, but not in a terminal state
  EXPECT_FLOAT_EQ(first[0].reward, 1.9f);
  EXPECT_FLOAT_EQ(first[0].discount, 0.9f * 0.9f);
  // A second episode starts from an empty accumulator.
  PlayEpisode(&acc, {5}, true, &replay);
  EXPECT_EQ(replay.size(), 3);
}

TEST(NStep, EveryTransitionKeepsItsEpisodesAlpha) {
  NStepAccumulator acc(3, 0.9f, 7);
  ReplayBuffer replay(16);
  float obs[7] = {0}, next[7] = {1};
  for (int t = 0; t < 4; ++t) acc.Add(obs, 0, 1.0f, next, t == 3, t == 3, &replay, 0.25f);
  acc.Add(obs, 0, 1.0f, next, true, true, &replay, 0.75f);  // the next episode, one step
  ASSERT_EQ(replay.size(), 5);
  ReplayBatch b;
  Rng rng(3);
  int low = 0, high = 0;
  for (int k = 0; k < 20; ++k) {
    replay.Sample(5, &rng, &b);
    for (int i = 0; i < 5; ++i) {
      ASSERT_TRUE(b.alpha[i] == 0.25f || b.alpha[i] == 0.75f) << b.alpha[i];
      (b.alpha[i] == 0.25f ? low : high) += 1;
      // The second episode's only transition is its 1-step one (discount 0.9, reward 1).
      if (b.alpha[i] == 0.75f) {
        EXPECT_FLOAT_EQ(b.discount[i], 0.9f);
      }
    }
  }
  EXPECT_GT(low, high);  // four transitions against one
}

TEST(NStep, OneStepStoresTheStepExactly) {
  NStepAccumulator acc(1, 0.99f, 7);
  ReplayBuffer replay(8);
  float obs[7] = {0}, next[7] = {1};
  acc.Add(obs, 3, -0.1f, next, false, false, &replay);
  ReplayBatch b;
  Rng rng(2);
  replay.Sample(1, &rng, &b);
  EXPECT_EQ(b.rewards[0], -0.1f);
  EXPECT_EQ(b.discount[0], 0.99f);
  EXPECT_EQ(b.actions[0], 3);
  EXPECT_EQ(acc.pending(), 0);
}

}  // namespace
}  // namespace engine
