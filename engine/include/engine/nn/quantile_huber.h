// The quantile Huber loss of IQN (paper eq. for rho_kappa and L(theta)).
// rho_kappa(delta; tau) = |tau - 1{delta < 0}| * L_kappa(delta) / kappa, with the Huber
// L_kappa(delta) = delta^2 / 2 if |delta| <= kappa, else kappa (|delta| - kappa / 2).
#pragma once

#include "engine/nn/tensor.h"

namespace engine {

enum class LossNorm {
  kPaper = 0,      // 1 / (N N') times the double sum (the paper's equation)
  kReference = 1,  // summed over the N current taus, averaged over N' (the reference code)
};

float Huber(float delta, float kappa);
float QuantileHuber(float delta, float tau, float kappa);

// pred: (B x N) current quantiles Z(s_b, a_b; taus(b, i)); target: (B x N') target samples
// r + gamma Z'(s', a'; tau'_j); delta_bij = target(b, j) - pred(b, i).
// Returns the loss averaged over the batch; when d_pred is not null, fills it with dLoss/dpred
// (B x N). The target is a constant (no gradient flows into it).
float QuantileHuberLoss(const Matrix& pred, const Matrix& target, const Matrix& taus, float kappa,
                        LossNorm norm, Matrix* d_pred);

}  // namespace engine
