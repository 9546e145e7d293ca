#include "engine/nn/optim.h"

#include <algorithm>
#include <cassert>
#include <cmath>

#include <Eigen/Core>

namespace engine {

Adam::Adam(const AdamConfig& config, const ParamList& params) : config_(config), params_(params) {
  m.reserve(params_.size());
  v.reserve(params_.size());
  for (const ParamSpan& span : params_) {
    m.emplace_back(static_cast<size_t>(span.size), 0.0f);
    v.emplace_back(static_cast<size_t>(span.size), 0.0f);
  }
}

namespace {

// The scalars of one Adam step. Like torch.optim.Adam, the bias corrections are computed in
// double from the step count and enter the float update as scalars, so long runs do not lose
// them to float rounding of b^t.
struct AdamStep {
  float step_size, bias_correction2_sqrt, beta1, beta2, one_minus_beta1, one_minus_beta2, eps;
};

AdamStep MakeAdamStep(const AdamConfig& c, int64_t step_count) {
  const double t = static_cast<double>(step_count);
  const double bias_correction1 = 1.0 - std::pow(static_cast<double>(c.beta1), t);
  const double bias_correction2 = 1.0 - std::pow(static_cast<double>(c.beta2), t);
  return {static_cast<float>(static_cast<double>(c.lr) / bias_correction1),
          static_cast<float>(std::sqrt(bias_correction2)),
          c.beta1,
          c.beta2,
          1.0f - c.beta1,
          1.0f - c.beta2,
          c.eps};
}

// Eigen arrays so the sqrt and the division vectorise (a scalar loop keeps std::sqrt's errno
// path and does not vectorise); the per-element operations and their order are the formula's.
void ApplyAdam(const AdamStep& a, float* value, const float* grad, float* m, float* v,
               Eigen::Index n) {
  Eigen::Map<Eigen::ArrayXf> p(value, n);
  const Eigen::Map<const Eigen::ArrayXf> g(grad, n);
  Eigen::Map<Eigen::ArrayXf> ms(m, n);
  Eigen::Map<Eigen::ArrayXf> vs(v, n);
  ms = a.beta1 * ms + a.one_minus_beta1 * g;
  vs = a.beta2 * vs + a.one_minus_beta2 * g * g;
  p -= a.step_size * ms / (vs.sqrt() / a.bias_correction2_sqrt + a.eps);
}

}  // namespace

void Adam::Step() {
  const AdamStep a = MakeAdamStep(config_, ++step_count);
  for (size_t s = 0; s < params_.size(); ++s) {
    ApplyAdam(a, params_[s].value, params_[s].grad, m[s].data(), v[s].data(),
              static_cast<Eigen::Index>(params_[s].size));
  }
}

void Adam::StepWithSoftUpdate(const ParamList& target, float tau, int threads) {
  assert(target.size() == params_.size());
  const AdamStep a = MakeAdamStep(config_, ++step_count);
  const float keep = 1.0f - tau;
  // Fixed 16k-float chunks (a multiple of every SIMD width) so the work splits the same way for
  // any thread count.
  constexpr int64_t kChunk = 16384;
  if (chunks_.empty()) {
    for (size_t s = 0; s < params_.size(); ++s)
      for (int64_t start = 0; start < params_[s].size; start += kChunk)
        chunks_.push_back({s, start, std::min(kChunk, params_[s].size - start)});
  }
  const int64_t n_chunks = static_cast<int64_t>(chunks_.size());
#pragma omp parallel for num_threads(std::max(1, threads)) schedule(static)
  for (int64_t c = 0; c < n_chunks; ++c) {
    const Chunk& ch = chunks_[static_cast<size_t>(c)];
    const Eigen::Index n = static_cast<Eigen::Index>(ch.size);
    ApplyAdam(a, params_[ch.span].value + ch.start, params_[ch.span].grad + ch.start,
              m[ch.span].data() + ch.start, v[ch.span].data() + ch.start, n);
    const Eigen::Map<const Eigen::ArrayXf> p(params_[ch.span].value + ch.start, n);
    Eigen::Map<Eigen::ArrayXf> tgt(target[ch.span].value + ch.start, n);
    tgt = tau * p + keep * tgt;
  }
}

float GlobalGradNorm(const ParamList& params, int threads) {
  // Vectorised float sums over short chunks, chunks added in double: accurate like a double sum
  // (each float partial adds only 1024 squares) at float speed (a double cast does not vectorise).
  // The chunk sums run on the learn threads; they are added in chunk order, so the result does
  // not depend on the thread count.
  constexpr int64_t kChunk = 1024;
  double sum = 0.0;
  std::vector<float> partial;
  for (const ParamSpan& span : params) {
    const Eigen::Index n_chunks = static_cast<Eigen::Index>((span.size + kChunk - 1) / kChunk);
    partial.assign(static_cast<size_t>(n_chunks), 0.0f);
    ParallelRows(
        n_chunks,
        [&](Eigen::Index c0, Eigen::Index c1) {
          for (Eigen::Index c = c0; c < c1; ++c) {
            const int64_t start = c * kChunk;
            const int64_t len = std::min(kChunk, span.size - start);
            partial[static_cast<size_t>(c)] =
                Eigen::Map<const Eigen::VectorXf>(span.grad + start, static_cast<Eigen::Index>(len))
                    .squaredNorm();
          }
        },
        /*min_parallel=*/64, EvenSplit(threads));
    for (float p : partial) sum += static_cast<double>(p);
  }
  return static_cast<float>(std::sqrt(sum));
}

float ClipGradNorm(const ParamList& params, float max_norm, int threads) {
  const float norm = GlobalGradNorm(params, threads);
  const float scale = max_norm / (norm + 1e-6f);
  // torch clips when the coefficient is below 1, not when norm > max_norm: the 1e-6 makes these
  // differ for norms within 1e-6 of max_norm.
  if (scale < 1.0f) {
    for (const ParamSpan& span : params) {
      ParallelRows(
          static_cast<Eigen::Index>(span.size),
          [&](Eigen::Index i0, Eigen::Index i1) {
            Eigen::Map<Eigen::ArrayXf>(span.grad + i0, i1 - i0) *= scale;
          },
          /*min_parallel=*/8192, EvenSplit(threads));
    }
  }
  return norm;
}

void SoftUpdate(const ParamList& source, const ParamList& target, float tau) {
  assert(source.size() == target.size());
  const float keep = 1.0f - tau;
  for (size_t s = 0; s < source.size() && s < target.size(); ++s) {
    const float* src = source[s].value;
    float* dst = target[s].value;
    assert(source[s].size == target[s].size);
    for (int64_t i = 0; i < target[s].size; ++i) dst[i] = tau * src[i] + keep * dst[i];
  }
}

void CopyParams(const ParamList& source, const ParamList& target) {
  assert(source.size() == target.size());
  for (size_t s = 0; s < source.size() && s < target.size(); ++s) {
    const float* src = source[s].value;
    float* dst = target[s].value;
    assert(source[s].size == target[s].size);
    for (int64_t i = 0; i < target[s].size; ++i) dst[i] = src[i];
  }
}

}  // namespace engine
