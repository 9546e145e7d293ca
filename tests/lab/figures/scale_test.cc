#include "lab/figures/scale.h"

#include <cmath>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

namespace figures {
namespace {

void ExpectValues(const Ticks& t, const std::vector<double>& want) {
  ASSERT_EQ(t.values.size(), want.size());
  for (size_t i = 0; i < want.size(); ++i) EXPECT_NEAR(t.values[i], want[i], 1e-12) << i;
}

// Expected steps worked out by hand: the smallest 1/2/5 x 10^k step with at most max ticks.
TEST(NiceTicks, ArenaInMetres) {
  const Ticks t = NiceTicks(-4, 4, 9);  // 0.5 would give 17 ticks, 1 gives 9
  EXPECT_DOUBLE_EQ(t.step, 1.0);
  ExpectValues(t, {-4, -3, -2, -1, 0, 1, 2, 3, 4});
  const Ticks coarse = NiceTicks(-4, 4, 5);  // 1 gives 9, 2 gives 5
  EXPECT_DOUBLE_EQ(coarse.step, 2.0);
  ExpectValues(coarse, {-4, -2, 0, 2, 4});
}

TEST(NiceTicks, FractionsAndTens) {
  const Ticks small = NiceTicks(0, 0.37, 6);  // 0.05 gives 8 ticks, 0.1 gives 4
  EXPECT_NEAR(small.step, 0.1, 1e-15);
  ExpectValues(small, {0, 0.1, 0.2, 0.3});
  const Ticks tens = NiceTicks(0, 23.7, 6);  // 2 gives 12, 5 gives 5
  EXPECT_DOUBLE_EQ(tens.step, 5.0);
  ExpectValues(tens, {0, 5, 10, 15, 20});
}

TEST(NiceTicks, SwappedDegenerateAndNonFinite) {
  ExpectValues(NiceTicks(4, -4, 5), {-4, -2, 0, 2, 4});
  const Ticks one = NiceTicks(1, 1, 5);
  ASSERT_FALSE(one.values.empty());
  bool has_one = false;
  for (double v : one.values) has_one |= std::fabs(v - 1.0) < 1e-12;
  EXPECT_TRUE(has_one);
  EXPECT_TRUE(NiceTicks(std::numeric_limits<double>::quiet_NaN(), 1, 5).values.empty());
  EXPECT_TRUE(NiceTicks(0, std::numeric_limits<double>::infinity(), 5).values.empty());
}

TEST(NiceDomain, WidensToTheStep) {
  const Ticks rtv = NiceDomain(0, 0.37, 6);  // 0.05 -> [0, 0.4] has 9 ticks; 0.1 has 5
  EXPECT_NEAR(rtv.step, 0.1, 1e-15);
  EXPECT_DOUBLE_EQ(rtv.lo, 0.0);
  EXPECT_NEAR(rtv.hi, 0.4, 1e-12);
  ExpectValues(rtv, {0, 0.1, 0.2, 0.3, 0.4});
  const Ticks time = NiceDomain(0, 8.3, 10);  // 0.5 -> 18 ticks; 1 -> [0, 9], 10 ticks
  EXPECT_DOUBLE_EQ(time.step, 1.0);
  EXPECT_DOUBLE_EQ(time.hi, 9.0);
  EXPECT_EQ(time.values.size(), 10u);
  const Ticks exact = NiceDomain(0, 1, 6);  // already on a 0.2 step: not widened further
  EXPECT_NEAR(exact.step, 0.2, 1e-15);
  EXPECT_DOUBLE_EQ(exact.hi, 1.0);
}

TEST(LinearScale, MapsValuesToPixels) {
  const LinearScale x = {-4, 4, 60, 500};
  EXPECT_DOUBLE_EQ(x.Map(-4), 60);
  EXPECT_DOUBLE_EQ(x.Map(0), 280);
  EXPECT_DOUBLE_EQ(x.Map(4), 500);
  EXPECT_DOUBLE_EQ(x.Map(1), 335);
  EXPECT_DOUBLE_EQ(x.Map(5), 555);         // extrapolates
  const LinearScale y = {-4, 4, 480, 40};  // bottom pixel first: y up on the page
  EXPECT_DOUBLE_EQ(y.Map(-4), 480);
  EXPECT_DOUBLE_EQ(y.Map(2.5), 122.5);
  EXPECT_DOUBLE_EQ(y.Length(0.1), 5.5);
  EXPECT_DOUBLE_EQ(x.Length(-2), 110);
  const LinearScale flat = {1, 1, 10, 20};
  EXPECT_DOUBLE_EQ(flat.Map(3), 10);
}

TEST(FormatTick, DecimalsFollowTheStep) {
  EXPECT_EQ(FormatTick(0.25, 0.05), "0.25");
  EXPECT_EQ(FormatTick(-2, 1), "-2");
  EXPECT_EQ(FormatTick(20, 5), "20");
  EXPECT_EQ(FormatTick(0.30000000000000004, 0.1), "0.3");
  EXPECT_EQ(FormatTick(-1e-17, 0.1), "0.0");  // never "-0.0"
  EXPECT_EQ(FormatTick(0.6, 0.2), "0.6");
}

}  // namespace
}  // namespace figures
