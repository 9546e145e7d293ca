// Linear layer y = x W + b on row-major batches, and ReLU. Forward and backward write into
// caller-owned buffers (resized only when the batch shape changes); Eigen does the products.
#pragma once

#include "engine/nn/tensor.h"
#include "engine/rng.h"

namespace engine {

class Linear {
 public:
  Linear() = default;
  Linear(int in_features, int out_features);

  // PyTorch's default nn.Linear initialisation: W and b ~ U(-1/sqrt(in), 1/sqrt(in)).
  void InitPytorchDefault(Rng* rng);

  // y = x W + b. x: (rows x in); y: (rows x out). A `balance` splits the rows between the
  // threads by its shares (the results are the same); without one the split is even.
  void Forward(const Matrix& x, Matrix* y, CoreBalance* balance = nullptr) const;
  // y = max(x W + b, 0): the bias and the ReLU share one pass over y.
  void ForwardRelu(const Matrix& x, Matrix* y, CoreBalance* balance = nullptr) const;
  // From the forward input x and dL/dy: overwrites grad_weight = x^T dy and grad_bias = sum_rows
  // dy; when dx is not null, dx = dy W^T (rows x in).
  void Backward(const Matrix& x, const Matrix& dy, Matrix* dx, CoreBalance* balance = nullptr);

  void AppendParams(ParamList* out);
  int in_features() const { return static_cast<int>(weight.rows()); }
  int out_features() const { return static_cast<int>(weight.cols()); }

  Matrix weight;        // (in x out): the transpose of PyTorch's (out x in) layout
  RowVector bias;       // (1 x out)
  Matrix grad_weight;   // (in x out)
  RowVector grad_bias;  // (1 x out)
};

// x = max(x, 0) elementwise.
void ReluInPlace(Matrix* x);
// dy *= (y > 0), where y is the ReLU's output.
void ReluBackwardInPlace(const Matrix& y, Matrix* dy, CoreBalance* balance = nullptr);

}  // namespace engine
