// Matrix types of the nn module: float32, row-major, so a batch is one row per sample (and, for
// the IQN, one row per (sample, tau) pair: row = b * n_taus + j).
#pragma once

#include <cstdint>
#include <vector>

// GCC 12.2 reports its own AVX-512 intrinsics (the `__Y = __Y` idiom) as uninitialised once
// Eigen's kernels are inlined under -march=native (GCC PR 105593, fixed in 12.3). Only those two
// warnings, only for code that lives in the headers included here.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <Eigen/Core>
#pragma GCC diagnostic pop

namespace engine {

using Matrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using RowVector = Eigen::Matrix<float, 1, Eigen::Dynamic>;

// One contiguous parameter tensor and its gradient, as optimisers, clipping, target updates and
// model files see it. The memory belongs to the layer; a span is a view.
struct ParamSpan {
  float* value = nullptr;
  float* grad = nullptr;
  int64_t size = 0;
};
using ParamList = std::vector<ParamSpan>;

int64_t ParamCount(const ParamList& params);

// Resizes `m` only when its shape differs, so buffers reused across calls never reallocate.
inline void EnsureShape(Matrix* m, Eigen::Index rows, Eigen::Index cols) {
  if (m->rows() != rows || m->cols() != cols) m->resize(rows, cols);
}

}  // namespace engine
