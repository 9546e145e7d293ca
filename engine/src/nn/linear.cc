#include "engine/nn/linear.h"

#include <cmath>

namespace engine {

Linear::Linear(int in_features, int out_features)
    : weight(Matrix::Zero(in_features, out_features)),
      bias(RowVector::Zero(out_features)),
      grad_weight(Matrix::Zero(in_features, out_features)),
      grad_bias(RowVector::Zero(out_features)) {}

void Linear::InitPytorchDefault(Rng* rng) {
  // nn.Linear's kaiming_uniform_(a = sqrt(5)) on W and its bias rule both reduce to
  // U(-1/sqrt(fan_in), 1/sqrt(fan_in)). The draw order (W in our storage order, then b) is part of
  // the contract: a seed must name the same network on every build.
  const float bound = 1.0f / std::sqrt(static_cast<float>(in_features()));
  float* w = weight.data();
  for (Eigen::Index i = 0; i < weight.size(); ++i) {
    w[i] = bound * (2.0f * rng->Uniform01f() - 1.0f);
  }
  for (Eigen::Index i = 0; i < bias.size(); ++i) {
    bias[i] = bound * (2.0f * rng->Uniform01f() - 1.0f);
  }
  grad_weight.setZero();
  grad_bias.setZero();
}

// The products are split over the learn threads here, each block a one-thread Eigen product,
// rather than left to Eigen's own parallel product: at the learning step's shapes the row split
// is as fast or faster, and the whole learning step faster (figures in docs/architecture.md,
// Threads; `artiqn bench --only sgemm` measures it). Each output row is computed by one thread, and
// a one-thread product's depth blocking depends only on the depth, so on cuts that are multiples of
// CoreBalance::kRowGranule the sums run in the same order whatever the thread count or the
// balance's shares: an IQN trains to the same weights on one and two threads.
constexpr Eigen::Index kMinRowsToSplit = 64;
// A decision's K = 32 rows (K = 64 in the paper preset) while training: split in two they run
// faster than on one thread, and faster than a split by output features, where each thread
// packs only half of W (docs/architecture.md, Threads).
constexpr Eigen::Index kMinRowsToSplitForward = 32;

namespace {

// y = x W + b, then max(y, 0) when `relu`. The bias is written first and the product added to
// it, block by block on the thread that owns the rows (Eigen would otherwise zero y before the
// product, and a bias pass follow).
void AffineRows(const Matrix& x, const Matrix& weight, const RowVector& bias, bool relu, Matrix* y,
                CoreBalance* balance) {
  EnsureShape(y, x.rows(), weight.cols());
  ParallelRows(
      y->rows(),
      [&](Eigen::Index r0, Eigen::Index r1) {
        auto block = y->middleRows(r0, r1 - r0);
        block.rowwise() = bias;
        block.noalias() += x.middleRows(r0, r1 - r0) * weight;
        if (relu) block = block.cwiseMax(0.0f);
      },
      kMinRowsToSplitForward, balance);
}

}  // namespace

void Linear::Forward(const Matrix& x, Matrix* y, CoreBalance* balance) const {
  AffineRows(x, weight, bias, /*relu=*/false, y, balance);
}

void Linear::ForwardRelu(const Matrix& x, Matrix* y, CoreBalance* balance) const {
  AffineRows(x, weight, bias, /*relu=*/true, y, balance);
}

void Linear::Backward(const Matrix& x, const Matrix& dy, Matrix* dx, CoreBalance* balance) {
  // grad_weight's rows are the input features: thread t owns a block of them, i.e. the product of
  // a block of x's columns with all of dy.
  ParallelRows(
      grad_weight.rows(),
      [&](Eigen::Index r0, Eigen::Index r1) {
        auto block = grad_weight.middleRows(r0, r1 - r0);
        block.setZero();
        block.noalias() += x.middleCols(r0, r1 - r0).transpose() * dy;
      },
      kMinRowsToSplit, balance);
  // Row by row keeps the reduction on contiguous, vectorised rows of the row-major dy.
  grad_bias.setZero();
  for (Eigen::Index r = 0; r < dy.rows(); ++r) grad_bias += dy.row(r);
  if (dx != nullptr) {
    EnsureShape(dx, dy.rows(), weight.rows());
    ParallelRows(
        dx->rows(),
        [&](Eigen::Index r0, Eigen::Index r1) {
          auto block = dx->middleRows(r0, r1 - r0);
          block.setZero();
          block.noalias() += dy.middleRows(r0, r1 - r0) * weight.transpose();
        },
        kMinRowsToSplit, balance);
  }
}

void Linear::AppendParams(ParamList* out) {
  out->push_back({weight.data(), grad_weight.data(), static_cast<int64_t>(weight.size())});
  out->push_back({bias.data(), grad_bias.data(), static_cast<int64_t>(bias.size())});
}

void ReluInPlace(Matrix* x) { *x = x->cwiseMax(0.0f); }

void ReluBackwardInPlace(const Matrix& y, Matrix* dy, CoreBalance* balance) {
  ParallelRows(
      dy->rows(),
      [&](Eigen::Index r0, Eigen::Index r1) {
        auto d = dy->middleRows(r0, r1 - r0).array();
        d = (y.middleRows(r0, r1 - r0).array() > 0.0f).select(d, 0.0f);
      },
      /*min_parallel=*/64, balance);
}

}  // namespace engine
