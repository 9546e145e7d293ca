#include "engine/nn/dqn_net.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "engine/nn/net_spec.h"
#include "engine/nn/tensor.h"
#include "engine/rng.h"
#include "tests/testutil/finite_diff.h"

namespace engine {
namespace {

using Params64 = std::vector<std::vector<double>>;

Matrix RandomMatrix(Eigen::Index rows, Eigen::Index cols, Rng* rng) {
  Matrix m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = 2.0f * rng->Uniform01f() - 1.0f;
  return m;
}

Params64 ToDouble(const ParamList& params) {
  Params64 out;
  for (const ParamSpan& span : params) out.emplace_back(span.value, span.value + span.size);
  return out;
}

std::vector<double> DenseRow(const std::vector<double>& x, const std::vector<double>& w,
                             const std::vector<double>& b, bool relu) {
  const size_t out = b.size();
  std::vector<double> y(b);
  for (size_t i = 0; i < x.size(); ++i) {
    for (size_t o = 0; o < out; ++o) y[o] += x[i] * w[i * out + o];
  }
  if (relu) {
    for (double& v : y) v = std::max(v, 0.0);
  }
  return y;
}

// sum(c .* Q) with Q from a scalar double evaluation of the DQN; p in Params() order.
double ReferenceLoss(const Params64& p, const Matrix& states, const Matrix& c,
                     Matrix* q_out = nullptr) {
  double sum = 0.0;
  if (q_out != nullptr) q_out->resize(states.rows(), c.cols());
  for (Eigen::Index b = 0; b < states.rows(); ++b) {
    std::vector<double> z(states.row(b).data(), states.row(b).data() + states.cols());
    z = DenseRow(z, p[0], p[1], true);
    z = DenseRow(z, p[2], p[3], true);
    z = DenseRow(z, p[4], p[5], true);
    z = DenseRow(z, p[6], p[7], false);
    for (Eigen::Index a = 0; a < c.cols(); ++a) {
      sum += z[a] * double{c(b, a)};
      if (q_out != nullptr) (*q_out)(b, a) = static_cast<float>(z[a]);
    }
  }
  return sum;
}

NetSpec TinySpec() {
  NetSpec spec;
  spec.obs_dim = 3;
  spec.hidden = 8;
  spec.n_actions = 4;
  return spec;
}

TEST(DqnNet, ForwardAndBackwardMatchScalarReference) {
  const NetSpec spec = TinySpec();
  DqnNet net(spec);
  Rng rng(41);
  net.Init(&rng);
  const Matrix states = RandomMatrix(5, spec.obs_dim, &rng);
  const Matrix c = RandomMatrix(5, spec.n_actions, &rng);
  DqnWorkspace ws;
  net.Forward(states, &ws);
  net.Backward(states, c, &ws);

  const ParamList params = net.Params();
  ASSERT_EQ(params.size(), 8u);
  Params64 p = ToDouble(params);
  Matrix expected_q;
  ReferenceLoss(p, states, c, &expected_q);
  EXPECT_TRUE(ws.q.isApprox(expected_q, 1e-5f));

  auto loss = [&] { return ReferenceLoss(p, states, c); };
  for (size_t s = 0; s < p.size(); ++s) {
    const double largest = testutil::ExpectGradientMatches(
        p[s].data(), params[s].grad, static_cast<int64_t>(p[s].size()), /*h=*/1e-6, loss,
        {/*abs=*/1e-5, /*rel=*/1e-4}, "span " + std::to_string(s));
    EXPECT_GT(largest, 1e-3) << "span " << s << ": an all-zero gradient would check nothing";
  }
}

TEST(DqnNet, ParamsInLayerOrderAndSeededInit) {
  const NetSpec spec = TinySpec();
  DqnNet a(spec), b(spec), c(spec);
  Rng ra(51), rb(51), rc(52);
  a.Init(&ra);
  b.Init(&rb);
  c.Init(&rc);
  EXPECT_EQ(ToDouble(a.Params()), ToDouble(b.Params()));
  EXPECT_NE(ToDouble(a.Params()), ToDouble(c.Params()));

  const ParamList params = a.Params();
  const Linear* layers[] = {&a.state_head, &a.fc1, &a.fc2, &a.out};
  for (int l = 0; l < 4; ++l) {
    EXPECT_EQ(params[2 * l].value, layers[l]->weight.data());
    EXPECT_EQ(params[2 * l + 1].value, layers[l]->bias.data());
  }
  EXPECT_EQ(ParamCount(params), (3 * 8 + 8) + 2 * (8 * 8 + 8) + (8 * 4 + 4));

  Rng replay(51);
  Linear head(3, 8), fc1(8, 8);
  head.InitPytorchDefault(&replay);
  fc1.InitPytorchDefault(&replay);
  EXPECT_EQ(a.state_head.weight, head.weight);
  EXPECT_EQ(a.fc1.weight, fc1.weight);
  EXPECT_LE(a.state_head.weight.cwiseAbs().maxCoeff(), 1.0f / std::sqrt(3.0f));
}

}  // namespace
}  // namespace engine
