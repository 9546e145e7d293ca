#include "engine/rl/replay.h"

#include <limits>
#include <set>

#include <gtest/gtest.h>

namespace engine {
namespace {

void AddNumbered(ReplayBuffer* rb, int i) {
  float obs[7], next[7];
  for (int d = 0; d < 7; ++d) {
    obs[d] = static_cast<float>(i);
    next[d] = static_cast<float>(i) + 0.5f;
  }
  rb->Add(obs, i % 12, static_cast<float>(-i), next, i % 3 == 0, 1.0f / static_cast<float>(i + 2),
          1.0f / static_cast<float>(i % 5 + 1));
}

TEST(ReplayBuffer, RingOverwritesTheOldest) {
  ReplayBuffer rb(4);
  for (int i = 0; i < 6; ++i) AddNumbered(&rb, i);
  EXPECT_EQ(rb.size(), 4);
  Rng rng(1);
  ReplayBatch batch;
  std::set<int> seen;
  for (int k = 0; k < 50; ++k) {
    rb.Sample(8, &rng, &batch);
    for (int b = 0; b < 8; ++b) {
      const int i = static_cast<int>(batch.states(b, 0));
      seen.insert(i);
      // Every field of a sample belongs to the same transition.
      EXPECT_FLOAT_EQ(batch.next_states(b, 6), static_cast<float>(i) + 0.5f);
      EXPECT_EQ(batch.actions[b], i % 12);
      EXPECT_FLOAT_EQ(batch.rewards[b], static_cast<float>(-i));
      EXPECT_FLOAT_EQ(batch.not_done[b], i % 3 == 0 ? 0.0f : 1.0f);
      EXPECT_FLOAT_EQ(batch.discount[b], 1.0f / static_cast<float>(i + 2));
      EXPECT_FLOAT_EQ(batch.alpha[b], 1.0f / static_cast<float>(i % 5 + 1));
    }
  }
  EXPECT_EQ(seen, (std::set<int>{2, 3, 4, 5}));  // 0 and 1 were overwritten
}

TEST(ReplayBuffer, SerializeRoundTripSamplesIdentically) {
  ReplayBuffer a(16);
  for (int i = 0; i < 21; ++i) AddNumbered(&a, i);
  ByteWriter w;
  a.Serialize(&w);
  ReplayBuffer b(16);
  ByteReader r(w.bytes().data(), w.bytes().size());
  ASSERT_TRUE(b.Deserialize(&r));
  EXPECT_EQ(r.remaining(), 0u);
  Rng ra(5), rb(5);
  ReplayBatch x, y;
  a.Sample(32, &ra, &x);
  b.Sample(32, &rb, &y);
  EXPECT_EQ(x.states, y.states);
  EXPECT_EQ(x.actions, y.actions);
  EXPECT_EQ(x.discount, y.discount);
  EXPECT_EQ(x.alpha, y.alpha);
  // New additions overwrite the same slot in both.
  AddNumbered(&a, 99);
  AddNumbered(&b, 99);
  a.Sample(32, &ra, &x);
  b.Sample(32, &rb, &y);
  EXPECT_EQ(x.next_states, y.next_states);
}

TEST(ReplayBuffer, DeserializeRefusesAnotherShape) {
  ReplayBuffer a(16);
  AddNumbered(&a, 1);
  ByteWriter w;
  a.Serialize(&w);
  ReplayBuffer other(32);
  ByteReader r(w.bytes().data(), w.bytes().size());
  EXPECT_FALSE(other.Deserialize(&r));
  ReplayBuffer same(16);
  ByteReader truncated(w.bytes().data(), w.bytes().size() - 3);
  EXPECT_FALSE(same.Deserialize(&truncated));
}

TEST(ReplayBuffer, DeserializeRefusesAnAlphaOutsideItsRange) {
  // alpha scales the taus of a CVaR target: 0 or above 1 in a checkpoint is corruption.
  for (float bad : {0.0f, 1.5f, std::numeric_limits<float>::quiet_NaN()}) {
    ReplayBuffer a(4);
    float obs[7] = {0}, next[7] = {1};
    a.Add(obs, 0, 0.0f, next, false, 0.99f, bad);
    ByteWriter w;
    a.Serialize(&w);
    ReplayBuffer b(4);
    ByteReader r(w.bytes().data(), w.bytes().size());
    EXPECT_FALSE(b.Deserialize(&r)) << bad;
  }
}

}  // namespace
}  // namespace engine
