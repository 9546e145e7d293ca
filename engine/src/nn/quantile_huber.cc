#include "engine/nn/quantile_huber.h"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace engine {

float Huber(float delta, float kappa) {
  const float a = std::abs(delta);
  return a <= kappa ? 0.5f * delta * delta : kappa * (a - 0.5f * kappa);
}

float QuantileHuber(float delta, float tau, float kappa) {
  const float weight = std::abs(tau - (delta < 0.0f ? 1.0f : 0.0f));
  return weight * Huber(delta, kappa) / kappa;
}

float QuantileHuberLoss(const Matrix& pred, const Matrix& target, const Matrix& taus, float kappa,
                        LossNorm norm, Matrix* d_pred) {
  assert(pred.rows() == target.rows() && pred.rows() == taus.rows());
  assert(pred.cols() == taus.cols());
  const Eigen::Index batch = pred.rows();
  const Eigen::Index n = pred.cols();
  const Eigen::Index n_prime = target.cols();
  // Both norms average over the batch and over N'; the paper's also averages over the N taus.
  double scale = 1.0 / (static_cast<double>(batch) * static_cast<double>(n_prime));
  if (norm == LossNorm::kPaper) scale /= static_cast<double>(n);
  const float scale_f = static_cast<float>(scale);
  const float inv_kappa = 1.0f / kappa;

  if (d_pred != nullptr) EnsureShape(d_pred, batch, n);
  double total = 0.0;
  for (Eigen::Index b = 0; b < batch; ++b) {
    for (Eigen::Index i = 0; i < n; ++i) {
      const float p = pred(b, i);
      const float tau = taus(b, i);
      double row_loss = 0.0;
      float row_grad = 0.0f;  // d(sum_j rho) / d delta, summed over j
      for (Eigen::Index j = 0; j < n_prime; ++j) {
        const float delta = target(b, j) - p;
        const float weight = std::abs(tau - (delta < 0.0f ? 1.0f : 0.0f));
        row_loss += static_cast<double>(weight * Huber(delta, kappa) * inv_kappa);
        row_grad += weight * std::clamp(delta, -kappa, kappa) * inv_kappa;
      }
      total += row_loss;
      // delta = target - pred, so d/dpred = -d/ddelta.
      if (d_pred != nullptr) (*d_pred)(b, i) = -scale_f * row_grad;
    }
  }
  return static_cast<float>(total * scale);
}

}  // namespace engine
