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

void Linear::Forward(const Matrix& x, Matrix* y) const {
  EnsureShape(y, x.rows(), weight.cols());
  // The bias is written first and the product added to it: Eigen would otherwise zero y on one
  // thread before the product, and a bias pass would follow.
  ParallelRows(y->rows(), [&](Eigen::Index r0, Eigen::Index r1) {
    y->middleRows(r0, r1 - r0).rowwise() = bias;
  });
  y->noalias() += x * weight;
}

void Linear::ForwardRelu(const Matrix& x, Matrix* y) const {
  Forward(x, y);
  ParallelRows(y->rows(), [&](Eigen::Index r0, Eigen::Index r1) {
    auto block = y->middleRows(r0, r1 - r0);
    block = block.cwiseMax(0.0f);
  });
}

namespace {
// `= product` makes Eigen zero the destination on one thread first; zeroing it here on the
// learn threads and adding the product computes the same sums.
void ZeroRows(Matrix* m) {
  ParallelRows(m->rows(),
               [m](Eigen::Index r0, Eigen::Index r1) { m->middleRows(r0, r1 - r0).setZero(); });
}
}  // namespace

void Linear::Backward(const Matrix& x, const Matrix& dy, Matrix* dx) {
  ZeroRows(&grad_weight);
  grad_weight.noalias() += x.transpose() * dy;
  // Row by row keeps the reduction on contiguous, vectorised rows of the row-major dy.
  grad_bias.setZero();
  for (Eigen::Index r = 0; r < dy.rows(); ++r) grad_bias += dy.row(r);
  if (dx != nullptr) {
    EnsureShape(dx, dy.rows(), weight.rows());
    ZeroRows(dx);
    dx->noalias() += dy * weight.transpose();
  }
}

void Linear::AppendParams(ParamList* out) {
  out->push_back({weight.data(), grad_weight.data(), static_cast<int64_t>(weight.size())});
  out->push_back({bias.data(), grad_bias.data(), static_cast<int64_t>(bias.size())});
}

void ReluInPlace(Matrix* x) { *x = x->cwiseMax(0.0f); }

void ReluBackwardInPlace(const Matrix& y, Matrix* dy) {
  ParallelRows(dy->rows(), [&](Eigen::Index r0, Eigen::Index r1) {
    auto d = dy->middleRows(r0, r1 - r0).array();
    d = (y.middleRows(r0, r1 - r0).array() > 0.0f).select(d, 0.0f);
  });
}

}  // namespace engine
