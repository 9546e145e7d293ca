#include "engine/rng.h"

#include <cmath>
#include <set>

#include <gtest/gtest.h>

namespace engine {
namespace {

TEST(Rng, SameSeedSameSequence) {
  Rng a(42), b(42), c(43);
  bool differs_from_other_seed = false;
  for (int i = 0; i < 1000; ++i) {
    const uint64_t x = a.NextU64();
    EXPECT_EQ(x, b.NextU64());
    differs_from_other_seed |= (x != c.NextU64());
  }
  EXPECT_TRUE(differs_from_other_seed);
}

TEST(Rng, StateRoundTripContinuesExactly) {
  Rng a(7);
  for (int i = 0; i < 10; ++i) a.Normal();  // leaves a spare normal pending
  Rng b(0);
  b.set_state(a.state());
  for (int i = 0; i < 100; ++i) EXPECT_EQ(a.Normal(), b.Normal());
}

TEST(Rng, UniformIntCoversClosedRangeUniformly) {
  Rng rng(1);
  int counts[7] = {};
  for (int i = 0; i < 70000; ++i) {
    const int64_t v = rng.UniformInt(0, 6);
    ASSERT_GE(v, 0);
    ASSERT_LE(v, 6);
    ++counts[v];
  }
  for (int c : counts) EXPECT_NEAR(c, 10000, 500);
}

TEST(Rng, NormalHasUnitMoments) {
  Rng rng(3);
  double sum = 0, sum2 = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double x = rng.Normal();
    sum += x;
    sum2 += x * x;
  }
  EXPECT_NEAR(sum / n, 0.0, 0.01);
  EXPECT_NEAR(sum2 / n, 1.0, 0.01);
}

TEST(Rng, Uniform01StaysInHalfOpenInterval) {
  Rng rng(5);
  for (int i = 0; i < 100000; ++i) {
    const float f = rng.Uniform01f();
    const double d = rng.Uniform01();
    ASSERT_GE(f, 0.0f);
    ASSERT_LT(f, 1.0f);
    ASSERT_GE(d, 0.0);
    ASSERT_LT(d, 1.0);
  }
}

TEST(DeriveSeed, DistinctStreamsAreDistinct) {
  std::set<uint64_t> seen;
  for (uint64_t n : {2, 6, 12})
    for (uint64_t i = 0; i < 100; ++i) seen.insert(DeriveSeed(1234, n, i));
  EXPECT_EQ(seen.size(), 300u);
  EXPECT_EQ(DeriveSeed(1, 2, 3), DeriveSeed(1, 2, 3));
}

}  // namespace
}  // namespace engine
