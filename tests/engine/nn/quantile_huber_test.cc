#include "engine/nn/quantile_huber.h"

#include <cmath>

#include <gtest/gtest.h>

#include "engine/nn/tensor.h"
#include "engine/rng.h"
#include "tests/testutil/finite_diff.h"

namespace engine {
namespace {

TEST(Huber, QuadraticInsideLinearOutside) {
  EXPECT_FLOAT_EQ(Huber(0.5f, 1.0f), 0.125f);
  EXPECT_FLOAT_EQ(Huber(-0.5f, 1.0f), 0.125f);
  EXPECT_FLOAT_EQ(Huber(1.0f, 1.0f), 0.5f);   // both branches agree at |delta| = kappa
  EXPECT_FLOAT_EQ(Huber(3.0f, 1.0f), 2.5f);   // 1 * (3 - 0.5)
  EXPECT_FLOAT_EQ(Huber(-3.0f, 2.0f), 4.0f);  // 2 * (3 - 1)
}

TEST(Huber, QuantileWeighting) {
  // |tau - 1{delta < 0}| * L / kappa
  EXPECT_FLOAT_EQ(QuantileHuber(3.0f, 0.25f, 2.0f), 0.25f * 4.0f / 2.0f);
  EXPECT_FLOAT_EQ(QuantileHuber(-3.0f, 0.25f, 2.0f), 0.75f * 4.0f / 2.0f);
  EXPECT_FLOAT_EQ(QuantileHuber(1.0f, 0.25f, 2.0f), 0.25f * 0.5f / 2.0f);
  EXPECT_FLOAT_EQ(QuantileHuber(0.0f, 0.25f, 1.0f), 0.0f);
}

// One state, N = N' = 2, kappa = 1; pred = (0, 1), taus = (0.25, 0.75), target = (0.5, 3).
//   i=0 (pred 0, tau 0.25): delta 0.5 -> 0.25 * 0.125 = 0.03125; delta 3 -> 0.25 * 2.5 = 0.625
//   i=1 (pred 1, tau 0.75): delta -0.5 -> |0.75 - 1| * 0.125 = 0.03125; delta 2 -> 0.75 * 1.5
//   = 1.125 double sum = 1.8125; paper: / (N N') = 0.453125; reference: / N' = 0.90625.
// rho'(delta) = weight * clamp(delta, -1, 1), dL/dpred_i = -scale * sum_j rho':
//   i=0: 0.25 * 0.5 + 0.25 * 1 = 0.375; i=1: 0.25 * -0.5 + 0.75 * 1 = 0.625.
struct HandExample {
  Matrix pred{{0.0f, 1.0f}};
  Matrix taus{{0.25f, 0.75f}};
  Matrix target{{0.5f, 3.0f}};
};

TEST(QuantileHuberLoss, HandComputedPaperNorm) {
  HandExample ex;
  Matrix d_pred;
  const float loss =
      QuantileHuberLoss(ex.pred, ex.target, ex.taus, 1.0f, LossNorm::kPaper, &d_pred);
  EXPECT_FLOAT_EQ(loss, 0.453125f);
  ASSERT_EQ(d_pred.rows(), 1);
  ASSERT_EQ(d_pred.cols(), 2);
  EXPECT_FLOAT_EQ(d_pred(0, 0), -0.375f / 4.0f);
  EXPECT_FLOAT_EQ(d_pred(0, 1), -0.625f / 4.0f);
}

TEST(QuantileHuberLoss, HandComputedReferenceNorm) {
  HandExample ex;
  Matrix d_pred;
  const float loss =
      QuantileHuberLoss(ex.pred, ex.target, ex.taus, 1.0f, LossNorm::kReference, &d_pred);
  EXPECT_FLOAT_EQ(loss, 0.90625f);
  EXPECT_FLOAT_EQ(d_pred(0, 0), -0.375f / 2.0f);
  EXPECT_FLOAT_EQ(d_pred(0, 1), -0.625f / 2.0f);
}

TEST(QuantileHuberLoss, AveragesOverTheBatch) {
  // A second state whose predictions equal its targets adds no loss: the mean halves.
  Matrix pred{{0.0f, 1.0f}, {2.0f, 2.0f}};
  Matrix taus{{0.25f, 0.75f}, {0.5f, 0.5f}};
  Matrix target{{0.5f, 3.0f}, {2.0f, 2.0f}};
  Matrix d_pred;
  const float loss = QuantileHuberLoss(pred, target, taus, 1.0f, LossNorm::kPaper, &d_pred);
  EXPECT_FLOAT_EQ(loss, 0.453125f / 2.0f);
  EXPECT_FLOAT_EQ(d_pred(0, 0), -0.375f / 8.0f);
  EXPECT_FLOAT_EQ(d_pred(1, 0), 0.0f);
  // Without d_pred only the loss is computed.
  EXPECT_FLOAT_EQ(QuantileHuberLoss(pred, target, taus, 1.0f, LossNorm::kPaper, nullptr), loss);
}

void CheckGradientByFiniteDifferences(LossNorm norm, float kappa) {
  Rng rng(static_cast<uint64_t>(norm) * 100 + 7);
  const int batch = 3, n = 4, n_prime = 5;
  Matrix pred(batch, n), taus(batch, n), target(batch, n_prime);
  for (Eigen::Index i = 0; i < pred.size(); ++i) {
    pred.data()[i] = 3.0f * (2.0f * rng.Uniform01f() - 1.0f);
    taus.data()[i] = rng.Uniform01f();
  }
  for (Eigen::Index i = 0; i < target.size(); ++i) {
    target.data()[i] = 3.0f * (2.0f * rng.Uniform01f() - 1.0f);
  }
  // Both Huber branches must be present, or a wrong branch could go unnoticed.
  int inside = 0, outside = 0;
  for (int b = 0; b < batch; ++b) {
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n_prime; ++j) {
        (std::abs(target(b, j) - pred(b, i)) <= kappa ? inside : outside) += 1;
      }
    }
  }
  ASSERT_GT(inside, 5);
  ASSERT_GT(outside, 5);

  Matrix d_pred;
  QuantileHuberLoss(pred, target, taus, kappa, norm, &d_pred);
  testutil::ExpectGradientMatches(
      pred.data(), d_pred.data(), pred.size(), /*h=*/1e-3f,
      [&] { return QuantileHuberLoss(pred, target, taus, kappa, norm, nullptr); },
      {/*abs=*/2e-4, /*rel=*/2e-3}, "d_pred");
}

TEST(QuantileHuberLoss, GradientMatchesFiniteDifferencesPaperNorm) {
  CheckGradientByFiniteDifferences(LossNorm::kPaper, 1.0f);
}

TEST(QuantileHuberLoss, GradientMatchesFiniteDifferencesReferenceNorm) {
  CheckGradientByFiniteDifferences(LossNorm::kReference, 1.0f);
}

TEST(QuantileHuberLoss, GradientMatchesFiniteDifferencesOtherKappa) {
  CheckGradientByFiniteDifferences(LossNorm::kReference, 2.0f);
}

}  // namespace
}  // namespace engine
