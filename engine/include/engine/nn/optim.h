// Adam, global-norm gradient clipping and target-network updates over a ParamList.
// Adam's moments are sized once at construction; Step() does not allocate.
#pragma once

#include <vector>

#include "engine/nn/tensor.h"

namespace engine {

struct AdamConfig {
  float lr = 2e-4f;  // paper Table I
  float beta1 = 0.9f;
  float beta2 = 0.999f;
  float eps = 1e-8f;  // PyTorch default, added to sqrt(v_hat)
};

// PyTorch-equivalent Adam (no weight decay, no amsgrad):
// m = b1 m + (1-b1) g; v = b2 v + (1-b2) g^2;
// p -= lr * (m / (1-b1^t)) / (sqrt(v / (1-b2^t)) + eps).
class Adam {
 public:
  Adam() = default;
  Adam(const AdamConfig& config, const ParamList& params);
  void Step();
  // Step(), then target = tau * p + (1 - tau) * target from the new weights, in one pass over
  // memory instead of two, in fixed chunks on up to `threads` OpenMP threads. The chunks do not
  // depend on the thread count, so neither do the results (they may differ from Step() followed
  // by SoftUpdate() in the last bit, where the compiler fuses a multiply-add differently).
  void StepWithSoftUpdate(const ParamList& target, float tau, int threads);

  const AdamConfig& config() const { return config_; }
  int64_t step_count = 0;                // t
  std::vector<std::vector<float>> m, v;  // one per span, same sizes

 private:
  struct Chunk {
    size_t span;
    int64_t start, size;
  };
  AdamConfig config_;
  ParamList params_;
  std::vector<Chunk> chunks_;  // built on first use
};

// sqrt(sum of all squared gradients), on `threads` threads (the result does not depend on them).
float GlobalGradNorm(const ParamList& params, int threads = 1);
// Scales all gradients by max_norm / (norm + 1e-6) when that factor is < 1 (torch's
// clip_grad_norm_; so also for norms within 1e-6 below max_norm), on `threads` threads. Returns
// the norm before clipping.
float ClipGradNorm(const ParamList& params, float max_norm, int threads = 1);
// target = tau * source + (1 - tau) * target, span by span. REQUIRES: identical layouts.
void SoftUpdate(const ParamList& source, const ParamList& target, float tau);
void CopyParams(const ParamList& source, const ParamList& target);

}  // namespace engine
