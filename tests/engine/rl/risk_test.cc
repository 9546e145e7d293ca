#include "engine/rl/risk.h"

#include <cmath>

#include <gtest/gtest.h>

namespace engine {
namespace {

TEST(RtvTaus, AreIOverNUpToTheMedian) {
  const std::vector<float> taus = RtvTaus(16);
  ASSERT_EQ(taus.size(), 8u);
  EXPECT_FLOAT_EQ(taus.front(), 1.0f / 16.0f);
  EXPECT_FLOAT_EQ(taus[3], 4.0f / 16.0f);
  EXPECT_FLOAT_EQ(taus.back(), 0.5f);
}

TEST(Rtv, PaperFormulaOnHandComputedNumbers) {
  // q at taus 1/16..8/16; median q(8/16) = 2. Deviations -6 -5 -4 -3 -2 -1.5 -1 0, squares sum
  // 36 + 25 + 16 + 9 + 4 + 2.25 + 1 + 0 = 93.25; RTV = 2/16 * 93.25 = 11.65625.
  const float q[8] = {-4, -3, -2, -1, 0, 0.5f, 1, 2};
  EXPECT_FLOAT_EQ(Rtv(q, 16, RtvFormula::kPaper), 11.65625f);
  // The reference's tcv = mean of the 8 squares / 4 = 93.25 / 32.
  EXPECT_FLOAT_EQ(Rtv(q, 16, RtvFormula::kReference), 2.9140625f);
}

TEST(Rtv, ZeroForADegenerateDistributionAndGrowsWithTheLowerTail) {
  const float flat[8] = {1, 1, 1, 1, 1, 1, 1, 1};
  EXPECT_FLOAT_EQ(Rtv(flat, 16, RtvFormula::kPaper), 0.0f);
  const float narrow[8] = {0.5f, 0.6f, 0.7f, 0.8f, 0.9f, 0.95f, 1.0f, 1.0f};
  const float wide[8] = {-5, -3, -1, 0, 0.5f, 0.8f, 0.9f, 1.0f};
  EXPECT_GT(Rtv(wide, 16, RtvFormula::kPaper), Rtv(narrow, 16, RtvFormula::kPaper));
}

TEST(SampleCvarTaus, StayInsideZeroAlpha) {
  Rng rng(1);
  float taus[1000];
  SampleCvarTaus(0.25f, 1000, &rng, taus);
  float max_tau = 0, sum = 0;
  for (float t : taus) {
    ASSERT_GE(t, 0.0f);
    ASSERT_LT(t, 0.25f);
    max_tau = std::max(max_tau, t);
    sum += t;
  }
  EXPECT_GT(max_tau, 0.24f);
  EXPECT_NEAR(sum / 1000, 0.125f, 0.01f);
}

TEST(Ewaf, StartsRiskNeutral) {
  EwafAdapter ewaf;
  // (10 e^3 + e^-3) / (10 (e^3 + e^-3)) = (200.8554 + 0.0498) / 201.3532 = 0.99778
  EXPECT_NEAR(ewaf.alpha(), 0.99778f, 1e-5f);
}

TEST(Ewaf, PaperUpdateOnHandComputedNumbers) {
  EwafAdapter ewaf;                                 // eta 0.5, b 9, w1 = 3, w2 = -3
  EXPECT_NEAR(ewaf.Update(1.0f), 0.99778f, 1e-5f);  // first RTV: nothing to difference yet
  // f = 3 - 1 = 2: w1 = 3 - 0.5*2 = 2, w2 = -3 + 1 = -2.
  // alpha = (10 e^2 + e^-2) / (10 (e^2 + e^-2)) = 74.025895 / 75.24391 = 0.983813
  const float alpha = ewaf.Update(3.0f);
  EXPECT_FLOAT_EQ(ewaf.w1(), 2.0f);
  EXPECT_FLOAT_EQ(ewaf.w2(), -2.0f);
  EXPECT_NEAR(alpha, 0.983813f, 1e-5f);
}

TEST(Ewaf, RisingRtvLowersAlphaFallingRtvRaisesIt) {
  EwafAdapter ewaf;
  ewaf.Update(0.0f);
  float prev = ewaf.alpha();
  for (int i = 1; i <= 10; ++i) {
    const float a = ewaf.Update(static_cast<float>(i));
    EXPECT_LT(a, prev);
    prev = a;
  }
  for (int i = 9; i >= 0; --i) {
    const float a = ewaf.Update(static_cast<float>(i));
    EXPECT_GT(a, prev);
    prev = a;
  }
}

TEST(Ewaf, AlphaStaysInsideItsRange) {
  EwafAdapter ewaf;  // b = 9 -> (0.1, 1)
  ewaf.Update(0.0f);
  ewaf.Update(1000.0f);  // a huge rise: w1 - w2 = 6 - 1000
  // The open bound 1/(b+1) is approached until float rounding reaches it, never crossed.
  EXPECT_GE(ewaf.alpha(), 0.1f);
  EXPECT_NEAR(ewaf.alpha(), 0.1f, 1e-4f);
  ewaf.Update(-3000.0f);  // a huge fall
  EXPECT_LE(ewaf.alpha(), 1.0f);
  EXPECT_NEAR(ewaf.alpha(), 1.0f, 1e-4f);
  EXPECT_TRUE(std::isfinite(ewaf.alpha()));
  EXPECT_NEAR(EwafAdapter::AlphaFromLogits(0.0f, 0.0f, 9.0f), 0.55f, 1e-6f);  // (10+1)/(10*2)
}

TEST(Ewaf, IgnoresNonFiniteRtv) {
  EwafAdapter ewaf;
  ewaf.Update(1.0f);
  const float before = ewaf.alpha();
  EXPECT_EQ(ewaf.Update(std::nanf("")), before);
  const float after = ewaf.Update(2.0f);
  EXPECT_EQ(after, ewaf.alpha());
  EXPECT_LT(after, before);  // the next finite RTV is differenced against 1.0
}

TEST(Ewaf, ReferenceVariantUsesWindowedSums) {
  EwafConfig config;
  config.variant = EwafVariant::kReference;
  config.eta = 2.0f;
  EwafAdapter ewaf(config);
  // RTVs 1,1: sums 1, 2 -> feedback (1 - 2) = -1, mean -1 -> w1 = 3 - 2 = 1, w2 = -3 + 2 = -1.
  ewaf.Update(1.0f);
  ewaf.Update(1.0f);
  EXPECT_FLOAT_EQ(ewaf.w1(), 1.0f);
  EXPECT_FLOAT_EQ(ewaf.w2(), -1.0f);
  // Once the window is full and RTV is constant, every feedback is 0 and alpha settles.
  for (int i = 0; i < 12; ++i) ewaf.Update(1.0f);
  const float settled = ewaf.alpha();
  ewaf.Update(1.0f);
  EXPECT_FLOAT_EQ(ewaf.alpha(), settled);
}

TEST(SelectEwafVariant, ASwitchTakesTheVariantsOwnStepSize) {
  EwafConfig c;  // paper, eta 0.5
  c.eta = 0.8f;
  SelectEwafVariant(&c, EwafVariant::kPaper);  // no switch: a chosen eta stays
  EXPECT_FLOAT_EQ(c.eta, 0.8f);
  SelectEwafVariant(&c, EwafVariant::kReference);
  EXPECT_EQ(c.variant, EwafVariant::kReference);
  EXPECT_FLOAT_EQ(c.eta, 2.0f);
  SelectEwafVariant(&c, EwafVariant::kPaper);
  EXPECT_FLOAT_EQ(c.eta, 0.5f);
  EXPECT_FLOAT_EQ(c.b, 9.0f);  // b is shared by both
  EXPECT_STREQ(EwafVariantName(EwafVariant::kReference), "reference");
}

}  // namespace
}  // namespace engine
