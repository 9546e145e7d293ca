#include "engine/nn/iqn_net.h"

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

Matrix RandomMatrix(Eigen::Index rows, Eigen::Index cols, float lo, float hi, Rng* rng) {
  Matrix m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = lo + (hi - lo) * rng->Uniform01f();
  return m;
}

Params64 ToDouble(const ParamList& params) {
  Params64 out;
  for (const ParamSpan& span : params) out.emplace_back(span.value, span.value + span.size);
  return out;
}

// y = relu?(x W + b) for one row, W (in x out) row-major: an independent scalar implementation.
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

// The IQN of iqn_net.h evaluated in double, one (state, tau) row at a time; p in Params() order.
Matrix ReferenceForward(const NetSpec& spec, const Params64& p, const Matrix& states,
                        const Matrix& taus, std::vector<double>* out64) {
  const Eigen::Index batch = states.rows(), n_taus = taus.cols();
  Matrix out(batch * n_taus, spec.n_actions);
  out64->assign(static_cast<size_t>(out.size()), 0.0);
  for (Eigen::Index b = 0; b < batch; ++b) {
    std::vector<double> s(static_cast<size_t>(spec.obs_dim));
    for (int i = 0; i < spec.obs_dim; ++i) s[i] = states(b, i);
    const std::vector<double> head = DenseRow(s, p[0], p[1], true);
    for (Eigen::Index j = 0; j < n_taus; ++j) {
      std::vector<double> cosf(static_cast<size_t>(spec.n_cos));
      for (int i = 0; i < spec.n_cos; ++i) cosf[i] = std::cos(M_PI * i * double{taus(b, j)});
      std::vector<double> z = DenseRow(cosf, p[2], p[3], true);
      for (int k = 0; k < spec.hidden; ++k) z[k] *= head[k];
      z = DenseRow(z, p[4], p[5], true);
      z = DenseRow(z, p[6], p[7], true);
      z = DenseRow(z, p[8], p[9], false);
      for (int a = 0; a < spec.n_actions; ++a) {
        (*out64)[static_cast<size_t>((b * n_taus + j) * spec.n_actions + a)] = z[a];
        out(b * n_taus + j, a) = static_cast<float>(z[a]);
      }
    }
  }
  return out;
}

double ReferenceLoss(const NetSpec& spec, const Params64& p, const Matrix& states,
                     const Matrix& taus, const Matrix& c) {
  std::vector<double> q;
  ReferenceForward(spec, p, states, taus, &q);
  double sum = 0.0;
  for (size_t i = 0; i < q.size(); ++i) sum += q[i] * double{c.data()[i]};
  return sum;
}

NetSpec TinySpec() {
  NetSpec spec;
  spec.obs_dim = 3;
  spec.hidden = 8;
  spec.n_cos = 4;
  spec.n_actions = 2;
  return spec;
}

TEST(IqnNet, ForwardMatchesScalarReference) {
  const NetSpec spec = TinySpec();
  IqnNet net(spec);
  Rng rng(21);
  net.Init(&rng);
  const Matrix states = RandomMatrix(3, spec.obs_dim, -1.0f, 1.0f, &rng);
  const Matrix taus = RandomMatrix(3, 5, 0.0f, 1.0f, &rng);
  IqnWorkspace ws;
  net.Forward(states, taus, &ws);
  ASSERT_EQ(ws.quantiles.rows(), 15);
  ASSERT_EQ(ws.quantiles.cols(), spec.n_actions);
  EXPECT_EQ(ws.batch, 3);
  EXPECT_EQ(ws.n_taus, 5);
  // Feature i = 0 is cos(0) = 1 for every tau, as in the reference.
  EXPECT_TRUE(ws.cos_features.col(0).isOnes());
  std::vector<double> q64;
  const Matrix expected = ReferenceForward(spec, ToDouble(net.Params()), states, taus, &q64);
  EXPECT_TRUE(ws.quantiles.isApprox(expected, 1e-5f)) << ws.quantiles << "\n\n" << expected;
}

TEST(IqnNet, BackwardMatchesFiniteDifferencesOfEveryLayer) {
  const NetSpec spec = TinySpec();
  IqnNet net(spec);
  Rng rng(22);
  net.Init(&rng);
  const Matrix states = RandomMatrix(3, spec.obs_dim, -1.0f, 1.0f, &rng);
  const Matrix taus = RandomMatrix(3, 5, 0.0f, 1.0f, &rng);
  const Matrix c = RandomMatrix(15, spec.n_actions, -1.0f, 1.0f, &rng);  // L = sum(c .* Z)
  IqnWorkspace ws;
  net.Forward(states, taus, &ws);
  net.Backward(states, c, &ws);

  const ParamList params = net.Params();
  ASSERT_EQ(params.size(), 10u);
  Params64 p = ToDouble(params);
  const char* names[] = {"state_head.W", "state_head.b", "tau_head.W", "tau_head.b", "fc1.W",
                         "fc1.b",        "fc2.W",        "fc2.b",      "out.W",      "out.b"};
  auto loss = [&] { return ReferenceLoss(spec, p, states, taus, c); };
  for (size_t s = 0; s < p.size(); ++s) {
    const double largest = testutil::ExpectGradientMatches(
        p[s].data(), params[s].grad, static_cast<int64_t>(p[s].size()), /*h=*/1e-6, loss,
        {/*abs=*/1e-5, /*rel=*/1e-4}, names[s]);
    EXPECT_GT(largest, 1e-3) << names[s] << ": an all-zero gradient would check nothing";
  }
}

TEST(IqnNet, BackwardOverwritesGradients) {
  const NetSpec spec = TinySpec();
  IqnNet net(spec);
  Rng rng(23);
  net.Init(&rng);
  const Matrix states = RandomMatrix(2, spec.obs_dim, -1.0f, 1.0f, &rng);
  const Matrix taus = RandomMatrix(2, 3, 0.0f, 1.0f, &rng);
  const Matrix c = RandomMatrix(6, spec.n_actions, -1.0f, 1.0f, &rng);
  IqnWorkspace ws;
  net.Forward(states, taus, &ws);
  net.Backward(states, c, &ws);
  const Params64 first = ToDouble(net.Params());
  std::vector<std::vector<float>> grads1;
  for (const ParamSpan& span : net.Params()) grads1.emplace_back(span.grad, span.grad + span.size);
  net.Backward(states, c, &ws);
  std::vector<std::vector<float>> grads2;
  for (const ParamSpan& span : net.Params()) grads2.emplace_back(span.grad, span.grad + span.size);
  EXPECT_EQ(grads1, grads2);
}

TEST(IqnNet, EachRowEqualsASingleStateSingleTauForward) {
  NetSpec spec;
  spec.hidden = 32;
  spec.n_cos = 16;
  IqnNet net(spec);
  Rng rng(24);
  net.Init(&rng);
  const int batch = 4, n_taus = 6;
  const Matrix states = RandomMatrix(batch, spec.obs_dim, -2.0f, 2.0f, &rng);
  const Matrix taus = RandomMatrix(batch, n_taus, 0.0f, 1.0f, &rng);
  IqnWorkspace ws, single;
  net.Forward(states, taus, &ws);
  for (int b = 0; b < batch; ++b) {
    for (int j = 0; j < n_taus; ++j) {
      const Matrix one_state = states.row(b);
      const Matrix one_tau = taus.block(b, j, 1, 1);
      net.Forward(one_state, one_tau, &single);
      ASSERT_EQ(single.quantiles.rows(), 1);
      const Matrix row = ws.quantiles.row(b * n_taus + j);
      EXPECT_TRUE(single.quantiles.isApprox(row, 1e-5f)) << "state " << b << " tau " << j;
    }
  }
}

TEST(IqnNet, WorkspaceServesDifferentShapes) {
  NetSpec spec;
  spec.hidden = 16;
  IqnNet net(spec);
  Rng rng(25);
  net.Init(&rng);
  const Matrix states = RandomMatrix(4, spec.obs_dim, -1.0f, 1.0f, &rng);
  const Matrix taus = RandomMatrix(4, 3, 0.0f, 1.0f, &rng);
  const Matrix pilot_state = states.topRows(1);
  const Matrix pilot_taus = RandomMatrix(1, 72, 0.0f, 1.0f, &rng);
  IqnWorkspace ws, fresh;
  net.Forward(states, taus, &ws);
  const Matrix first = ws.quantiles;
  const float* data = ws.quantiles.data();
  net.Forward(states, taus, &ws);
  EXPECT_EQ(ws.quantiles.data(), data);  // same shape: no reallocation
  net.Forward(pilot_state, pilot_taus, &ws);
  net.Forward(pilot_state, pilot_taus, &fresh);
  EXPECT_EQ(ws.quantiles, fresh.quantiles);
  net.Forward(states, taus, &ws);
  EXPECT_EQ(ws.quantiles, first);
}

TEST(IqnNet, ParamsInLayerOrder) {
  NetSpec spec;  // the paper's network
  IqnNet net(spec);
  const ParamList params = net.Params();
  ASSERT_EQ(params.size(), 10u);
  const Linear* layers[] = {&net.state_head, &net.tau_head, &net.fc1, &net.fc2, &net.out};
  for (int l = 0; l < 5; ++l) {
    EXPECT_EQ(params[2 * l].value, layers[l]->weight.data());
    EXPECT_EQ(params[2 * l].grad, layers[l]->grad_weight.data());
    EXPECT_EQ(params[2 * l + 1].value, layers[l]->bias.data());
    EXPECT_EQ(params[2 * l + 1].grad, layers[l]->grad_bias.data());
  }
  EXPECT_EQ(net.state_head.in_features(), 7);
  EXPECT_EQ(net.tau_head.in_features(), 64);
  EXPECT_EQ(net.out.out_features(), 12);
  // 7*512+512 + 64*512+512 + 2*(512*512+512) + 512*12+12
  EXPECT_EQ(ParamCount(params), 4096 + 33280 + 2 * 262656 + 6156);
}

TEST(IqnNet, InitDrawsLayersInOrderAndIsSeeded) {
  const NetSpec spec = TinySpec();
  IqnNet a(spec), b(spec), c(spec);
  Rng ra(31), rb(31), rc(32);
  a.Init(&ra);
  b.Init(&rb);
  c.Init(&rc);
  EXPECT_EQ(ToDouble(a.Params()), ToDouble(b.Params()));
  EXPECT_NE(ToDouble(a.Params()), ToDouble(c.Params()));

  Rng replay(31);
  Linear layers[] = {Linear(3, 8), Linear(4, 8), Linear(8, 8), Linear(8, 8), Linear(8, 2)};
  for (Linear& layer : layers) layer.InitPytorchDefault(&replay);
  EXPECT_EQ(a.state_head.weight, layers[0].weight);
  EXPECT_EQ(a.tau_head.weight, layers[1].weight);
  EXPECT_EQ(a.fc1.bias, layers[2].bias);
  EXPECT_EQ(a.fc2.weight, layers[3].weight);
  EXPECT_EQ(a.out.bias, layers[4].bias);
  EXPECT_LE(a.tau_head.weight.cwiseAbs().maxCoeff(), 0.5f);  // 1 / sqrt(4)
}

TEST(IqnForwardFlops, CountsTwoMnkPerProduct) {
  const NetSpec spec;
  // 32 states x 16 taus = 512 rows: 2*32*7*512 + 2*512*64*512 + 2*2*512^3 + 2*512*512*12
  EXPECT_DOUBLE_EQ(IqnForwardFlops(spec, 32, 16), 229376.0 + 33554432.0 + 536870912.0 + 6291456.0);
}

}  // namespace
}  // namespace engine
