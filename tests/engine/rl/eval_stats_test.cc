// The comparison statistics on hand-computed numbers.
#include "engine/rl/eval_stats.h"

#include <cmath>

#include <gtest/gtest.h>

namespace engine {
namespace {

TEST(EvalStats, MeanOverThreeSeedsUsesStudentT) {
  // mean 0.8, sd 0.1, half width t(0.975, 2) * 0.1 / sqrt(3) = 4.3027 * 0.057735 = 0.248416
  const SeedMean m = MeanOverSeeds({0.7, 0.8, 0.9});
  EXPECT_EQ(m.n, 3);
  EXPECT_NEAR(m.mean, 0.8, 1e-12);
  EXPECT_NEAR(m.sd, 0.1, 1e-12);
  EXPECT_NEAR(m.lo, 0.551584, 1e-5);
  EXPECT_NEAR(m.hi, 1.048416, 1e-5);
}

TEST(EvalStats, OneSeedHasNoSpread) {
  const SeedMean m = MeanOverSeeds({0.6});
  EXPECT_DOUBLE_EQ(m.mean, 0.6);
  EXPECT_DOUBLE_EQ(m.lo, 0.6);
  EXPECT_DOUBLE_EQ(m.hi, 0.6);
  EXPECT_EQ(MeanOverSeeds({}).n, 0);
}

TEST(EvalStats, StudentQuantilesMatchTables) {
  EXPECT_NEAR(StudentT975(1), 12.7062, 1e-4);
  EXPECT_NEAR(StudentT975(2), 4.3027, 1e-4);
  EXPECT_NEAR(StudentT975(30), 2.0423, 1e-4);
  EXPECT_NEAR(StudentT975(40), 2.0211, 2e-4);  // beyond the table: the expansion
  EXPECT_NEAR(StudentT975(120), 1.9799, 2e-4);
  EXPECT_THROW(StudentT975(0), std::invalid_argument);
}

TEST(EvalStats, SignTestIsTheExactBinomial) {
  EXPECT_NEAR(SignTestPValue(0, 5), 2.0 / 32.0, 1e-12);
  EXPECT_NEAR(SignTestPValue(5, 5), 2.0 / 32.0, 1e-12);
  EXPECT_NEAR(SignTestPValue(1, 10), 22.0 / 1024.0, 1e-12);
  EXPECT_DOUBLE_EQ(SignTestPValue(2, 5), 1.0);  // 2 * (1 + 5 + 10) / 32 capped at 1
  EXPECT_DOUBLE_EQ(SignTestPValue(0, 0), 1.0);
  // Large n stays finite: 60 of 100 gives p ~ 0.0569 (two-sided exact).
  EXPECT_NEAR(SignTestPValue(60, 100), 0.056887, 1e-5);
}

TEST(EvalStats, PairedComparisonOnSixEnvironments) {
  const std::vector<bool> a = {true, true, true, false, true, false};
  const std::vector<bool> b = {true, false, false, false, true, true};
  const PairedComparison c = ComparePaired(a, b);
  EXPECT_EQ(c.n, 6);
  EXPECT_EQ(c.only_a, 2);
  EXPECT_EQ(c.only_b, 1);
  EXPECT_NEAR(c.rate_a, 4.0 / 6.0, 1e-12);
  EXPECT_NEAR(c.rate_b, 0.5, 1e-12);
  EXPECT_NEAR(c.diff, 1.0 / 6.0, 1e-12);
  // d = {0, 1, 1, 0, 0, -1}: sample variance (3 - 6/36) / 5 = 0.566667, se = 0.307318
  EXPECT_NEAR(c.diff_hi - c.diff, 1.959964 * 0.307318, 1e-5);
  EXPECT_NEAR(c.diff - c.diff_lo, c.diff_hi - c.diff, 1e-12);
  EXPECT_DOUBLE_EQ(c.p_value, 1.0);  // 2 vs 1 discordant pairs: 2 * (1 + 3) / 8
}

TEST(EvalStats, PairedComparisonRejectsUnequalSizes) {
  EXPECT_THROW(ComparePaired({true}, {true, false}), std::invalid_argument);
}

}  // namespace
}  // namespace engine
