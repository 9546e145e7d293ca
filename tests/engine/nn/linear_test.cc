#include "engine/nn/linear.h"

#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "engine/nn/tensor.h"
#include "engine/rng.h"
#include "tests/testutil/finite_diff.h"

namespace engine {
namespace {

Matrix RandomMatrix(Eigen::Index rows, Eigen::Index cols, float scale, Rng* rng) {
  Matrix m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i)
    m.data()[i] = scale * (2.0f * rng->Uniform01f() - 1.0f);
  return m;
}

// L = sum(c .* y): a random linear functional, so dL/dy = c.
double Functional(const Matrix& y, const Matrix& c) {
  double sum = 0.0;
  for (Eigen::Index i = 0; i < y.size(); ++i) {
    sum += static_cast<double>(y.data()[i]) * static_cast<double>(c.data()[i]);
  }
  return sum;
}

// The layer computes in float, so a coarse step keeps float rounding small against the
// difference quotient; the losses here are linear in each element, so the step costs nothing.
template <class Loss>
void ExpectGradientMatches(float* values, const float* analytic, Eigen::Index size, Loss loss,
                           const char* what) {
  testutil::ExpectGradientMatches(values, analytic, size, /*h=*/1e-2f, loss,
                                  {/*abs=*/1e-3, /*rel=*/1e-3}, what);
}

TEST(Linear, ForwardMatchesScalarLoop) {
  Rng rng(1);
  Linear layer(3, 4);
  layer.InitPytorchDefault(&rng);
  const Matrix x = RandomMatrix(5, 3, 1.0f, &rng);
  Matrix y;
  layer.Forward(x, &y);
  ASSERT_EQ(y.rows(), 5);
  ASSERT_EQ(y.cols(), 4);
  for (int r = 0; r < 5; ++r) {
    for (int o = 0; o < 4; ++o) {
      double expected = layer.bias[o];
      for (int i = 0; i < 3; ++i) expected += double{x(r, i)} * double{layer.weight(i, o)};
      EXPECT_NEAR(y(r, o), expected, 1e-6);
    }
  }
}

TEST(Linear, ForwardReluIsReluOfForward) {
  Rng rng(2);
  Linear layer(6, 7);
  layer.InitPytorchDefault(&rng);
  const Matrix x = RandomMatrix(9, 6, 2.0f, &rng);
  Matrix y, y_relu;
  layer.Forward(x, &y);
  layer.ForwardRelu(x, &y_relu);
  int negatives = 0;
  for (Eigen::Index i = 0; i < y.size(); ++i) {
    negatives += y.data()[i] < 0.0f;
    EXPECT_EQ(y_relu.data()[i], std::max(y.data()[i], 0.0f));
  }
  EXPECT_GT(negatives, 0);  // the test would not see a missing ReLU otherwise
}

TEST(Linear, BackwardMatchesFiniteDifferences) {
  Rng rng(3);
  Linear layer(4, 3);
  layer.InitPytorchDefault(&rng);
  Matrix x = RandomMatrix(6, 4, 1.0f, &rng);
  const Matrix c = RandomMatrix(6, 3, 1.0f, &rng);
  Matrix y, dx;
  layer.Forward(x, &y);
  layer.Backward(x, c, &dx);
  ASSERT_EQ(dx.rows(), 6);
  ASSERT_EQ(dx.cols(), 4);
  Matrix scratch;
  auto loss = [&] {
    layer.Forward(x, &scratch);
    return Functional(scratch, c);
  };
  ExpectGradientMatches(layer.weight.data(), layer.grad_weight.data(), layer.weight.size(), loss,
                        "W");
  ExpectGradientMatches(layer.bias.data(), layer.grad_bias.data(), layer.bias.size(), loss, "b");
  ExpectGradientMatches(x.data(), dx.data(), x.size(), loss, "x");
}

TEST(Linear, BackwardWithoutDxStillFillsParameterGradients) {
  Rng rng(4);
  Linear layer(2, 2);
  layer.InitPytorchDefault(&rng);
  const Matrix x = RandomMatrix(3, 2, 1.0f, &rng);
  const Matrix dy = RandomMatrix(3, 2, 1.0f, &rng);
  layer.grad_weight.setConstant(99.0f);  // Backward overwrites, it does not accumulate
  layer.grad_bias.setConstant(99.0f);
  layer.Backward(x, dy, nullptr);
  const Matrix expected_w = x.transpose() * dy;
  const RowVector expected_b = dy.colwise().sum();
  EXPECT_TRUE(layer.grad_weight.isApprox(expected_w, 1e-6f));
  EXPECT_TRUE(layer.grad_bias.isApprox(expected_b, 1e-6f));
}

// The learning step splits every product over its threads by rows (of y and dx, and of
// grad_weight, i.e. x's columns). Shapes with row counts that do not divide evenly check that
// the blocks cover every row exactly once; the reference is a double-precision loop.
TEST(Linear, SplitOverTwoThreadsEveryRowIsComputedOnce) {
  CoreBalance* two = EvenSplit(2);
  Rng rng(8);
  Linear layer(131, 67);  // 131 input features: grad_weight's rows split unevenly too
  layer.InitPytorchDefault(&rng);
  const Matrix x = RandomMatrix(203, 131, 1.0f, &rng);
  const Matrix dy = RandomMatrix(203, 67, 1.0f, &rng);
  Matrix y, y_relu, dx;
  layer.grad_weight.setConstant(99.0f);
  layer.Forward(x, &y, two);
  layer.ForwardRelu(x, &y_relu, two);
  layer.Backward(x, dy, &dx, two);
  for (Eigen::Index r = 0; r < x.rows(); ++r) {
    for (Eigen::Index o = 0; o < layer.out_features(); ++o) {
      double expected = layer.bias[o];
      for (Eigen::Index i = 0; i < x.cols(); ++i)
        expected += double{x(r, i)} * double{layer.weight(i, o)};
      ASSERT_NEAR(y(r, o), expected, 1e-4) << "y row " << r;
      ASSERT_NEAR(y_relu(r, o), std::max(expected, 0.0), 1e-4) << "relu row " << r;
    }
    for (Eigen::Index i = 0; i < x.cols(); ++i) {
      double expected = 0.0;
      for (Eigen::Index o = 0; o < dy.cols(); ++o)
        expected += double{dy(r, o)} * double{layer.weight(i, o)};
      ASSERT_NEAR(dx(r, i), expected, 1e-4) << "dx row " << r;
    }
  }
  for (Eigen::Index i = 0; i < x.cols(); ++i) {
    for (Eigen::Index o = 0; o < dy.cols(); ++o) {
      double expected = 0.0;
      for (Eigen::Index r = 0; r < x.rows(); ++r) expected += double{x(r, i)} * double{dy(r, o)};
      ASSERT_NEAR(layer.grad_weight(i, o), expected, 1e-3) << "grad_weight row " << i;
    }
  }
}

TEST(Linear, BuffersAreReusedWhenShapesRepeat) {
  Rng rng(5);
  Linear layer(8, 8);
  layer.InitPytorchDefault(&rng);
  const Matrix x = RandomMatrix(4, 8, 1.0f, &rng);
  Matrix y, dx;
  layer.Forward(x, &y);
  layer.Backward(x, y, &dx);
  const float* y_data = y.data();
  const float* dx_data = dx.data();
  layer.ForwardRelu(x, &y);
  layer.Backward(x, y, &dx);
  EXPECT_EQ(y.data(), y_data);
  EXPECT_EQ(dx.data(), dx_data);
}

TEST(Relu, ForwardAndBackward) {
  Matrix x(2, 3);
  x << -1.0f, 0.5f, 0.0f, 2.0f, -0.25f, 3.0f;
  ReluInPlace(&x);
  Matrix expected(2, 3);
  expected << 0.0f, 0.5f, 0.0f, 2.0f, 0.0f, 3.0f;
  EXPECT_EQ(x, expected);
  Matrix dy = Matrix::Constant(2, 3, 7.0f);
  ReluBackwardInPlace(x, &dy);
  Matrix expected_dy(2, 3);
  expected_dy << 0.0f, 7.0f, 0.0f, 7.0f, 0.0f, 7.0f;
  EXPECT_EQ(dy, expected_dy);
}

TEST(Relu, BackwardMatchesFiniteDifferences) {
  Rng rng(6);
  Matrix x = RandomMatrix(5, 6, 1.0f, &rng);
  // Keep every input well away from the kink so the step h never crosses it.
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    float& v = x.data()[i];
    if (std::abs(v) < 0.1f) v = v < 0.0f ? -0.1f : 0.1f;
  }
  const Matrix c = RandomMatrix(5, 6, 1.0f, &rng);
  Matrix y = x;
  ReluInPlace(&y);
  Matrix dx = c;
  ReluBackwardInPlace(y, &dx);
  auto loss = [&] {
    Matrix r = x;
    ReluInPlace(&r);
    return Functional(r, c);
  };
  ExpectGradientMatches(x.data(), dx.data(), x.size(), loss, "x");
}

TEST(LinearInit, RespectsPytorchBounds) {
  Rng rng(7);
  Linear layer(25, 300);  // bound 0.2
  layer.InitPytorchDefault(&rng);
  const float bound = 0.2f;
  EXPECT_LE(layer.weight.cwiseAbs().maxCoeff(), bound);
  EXPECT_LE(layer.bias.cwiseAbs().maxCoeff(), bound);
  // 7,500 uniform draws fill the interval: the extremes come close to the bound, the mean to 0.
  EXPECT_GT(layer.weight.maxCoeff(), 0.99f * bound);
  EXPECT_LT(layer.weight.minCoeff(), -0.99f * bound);
  EXPECT_NEAR(layer.weight.mean(), 0.0f, 0.01f);
}

TEST(LinearInit, DrawsWeightsRowMajorThenBias) {
  Linear layer(2, 3);
  Rng rng(8);
  layer.InitPytorchDefault(&rng);
  Rng replay(8);
  const float bound = 1.0f / std::sqrt(2.0f);
  for (int i = 0; i < 2; ++i) {
    for (int o = 0; o < 3; ++o) {
      EXPECT_EQ(layer.weight(i, o), bound * (2.0f * replay.Uniform01f() - 1.0f));
    }
  }
  for (int o = 0; o < 3; ++o) EXPECT_EQ(layer.bias[o], bound * (2.0f * replay.Uniform01f() - 1.0f));
}

TEST(LinearInit, SeedDeterminesWeights) {
  Linear a(16, 16), b(16, 16), c(16, 16);
  Rng ra(11), rb(11), rc(12);
  a.InitPytorchDefault(&ra);
  b.InitPytorchDefault(&rb);
  c.InitPytorchDefault(&rc);
  EXPECT_EQ(a.weight, b.weight);
  EXPECT_EQ(a.bias, b.bias);
  EXPECT_NE(a.weight, c.weight);
}

TEST(ParamCount, SumsSpanSizes) {
  Linear layer(5, 3);
  ParamList params;
  layer.AppendParams(&params);
  ASSERT_EQ(params.size(), 2u);
  EXPECT_EQ(params[0].value, layer.weight.data());
  EXPECT_EQ(params[0].grad, layer.grad_weight.data());
  EXPECT_EQ(params[1].value, layer.bias.data());
  EXPECT_EQ(params[1].grad, layer.grad_bias.data());
  EXPECT_EQ(ParamCount(params), 5 * 3 + 3);
}

}  // namespace
}  // namespace engine
