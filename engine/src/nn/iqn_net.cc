#include "engine/nn/iqn_net.h"

#include <cassert>
#include <cmath>

namespace engine {

IqnNet::IqnNet(const NetSpec& spec)
    : state_head(spec.obs_dim, spec.hidden),
      tau_head(spec.n_cos, spec.hidden),
      fc1(spec.hidden, spec.hidden),
      fc2(spec.hidden, spec.hidden),
      out(spec.hidden, spec.n_actions),
      spec_(spec),
      cos_freqs_(spec.n_cos) {
  // Rounded once from double, as the reference builds its frequency tensor from numpy's pi * i.
  for (int i = 0; i < spec.n_cos; ++i) cos_freqs_[i] = static_cast<float>(M_PI * i);
}

void IqnNet::Init(Rng* rng) {
  state_head.InitPytorchDefault(rng);
  tau_head.InitPytorchDefault(rng);
  fc1.InitPytorchDefault(rng);
  fc2.InitPytorchDefault(rng);
  out.InitPytorchDefault(rng);
}

void IqnNet::Forward(const Matrix& states, const Matrix& taus, IqnWorkspace* ws) const {
  assert(states.rows() == taus.rows() && states.cols() == spec_.obs_dim);
  const Eigen::Index batch = states.rows();
  const Eigen::Index n_taus = taus.cols();
  const Eigen::Index rows = batch * n_taus;
  ws->batch = static_cast<int>(batch);
  ws->n_taus = static_cast<int>(n_taus);

  // Row-major taus are already laid out as the (b * n_taus + j) rows of the tau embedding.
  const Eigen::Map<const Eigen::VectorXf> tau_column(taus.data(), rows);
  EnsureShape(&ws->cos_features, rows, spec_.n_cos);
  ws->cos_features.noalias() = tau_column * cos_freqs_;
  ws->cos_features.array() = ws->cos_features.array().cos();

  // The state head runs once per state, not once per (state, tau) row: the broadcast happens in
  // the product below.
  CoreBalance* balance = ws->balance;
  state_head.ForwardRelu(states, &ws->head, balance);
  tau_head.ForwardRelu(ws->cos_features, &ws->tau_embed, balance);

  EnsureShape(&ws->product, rows, spec_.hidden);
  ParallelRows(
      batch,
      [&](Eigen::Index b0, Eigen::Index b1) {
        for (Eigen::Index b = b0; b < b1; ++b) {
          ws->product.middleRows(b * n_taus, n_taus).array() =
              ws->tau_embed.middleRows(b * n_taus, n_taus).array().rowwise() *
              ws->head.row(b).array();
        }
      },
      /*min_parallel=*/8, balance);

  fc1.ForwardRelu(ws->product, &ws->hidden1, balance);
  fc2.ForwardRelu(ws->hidden1, &ws->hidden2, balance);
  out.Forward(ws->hidden2, &ws->quantiles, balance);
}

void IqnNet::Backward(const Matrix& states, const Matrix& d_quantiles, IqnWorkspace* ws) {
  const Eigen::Index batch = ws->batch;
  const Eigen::Index n_taus = ws->n_taus;
  assert(d_quantiles.rows() == batch * n_taus && d_quantiles.cols() == spec_.n_actions);
  assert(states.rows() == batch);

  CoreBalance* balance = ws->balance;
  out.Backward(ws->hidden2, d_quantiles, &ws->d_hidden2, balance);
  ReluBackwardInPlace(ws->hidden2, &ws->d_hidden2, balance);
  fc2.Backward(ws->hidden1, ws->d_hidden2, &ws->d_hidden1, balance);
  ReluBackwardInPlace(ws->hidden1, &ws->d_hidden1, balance);
  fc1.Backward(ws->product, ws->d_hidden1, &ws->d_product, balance);

  // z = h (.) phi with h shared by a state's n_taus rows: dphi = dz (.) h, and dh sums dz (.) phi
  // over those rows. Both ReLU masks are applied in the same pass.
  EnsureShape(&ws->d_tau_embed, batch * n_taus, spec_.hidden);
  EnsureShape(&ws->d_head, batch, spec_.hidden);
  ParallelRows(
      batch,
      [&](Eigen::Index b0, Eigen::Index b1) {
        for (Eigen::Index b = b0; b < b1; ++b) {
          auto d_head_row = ws->d_head.row(b);
          d_head_row.setZero();
          const auto head_row = ws->head.row(b);
          for (Eigen::Index j = 0; j < n_taus; ++j) {
            const Eigen::Index r = b * n_taus + j;
            const auto d_z = ws->d_product.row(r).array();
            const auto phi = ws->tau_embed.row(r).array();
            d_head_row.array() += d_z * phi;
            ws->d_tau_embed.row(r).array() = (phi > 0.0f).select(d_z * head_row.array(), 0.0f);
          }
          d_head_row.array() = (head_row.array() > 0.0f).select(d_head_row.array(), 0.0f);
        }
      },
      /*min_parallel=*/8, balance);

  // Neither the taus nor the states need a gradient: skip both input products.
  tau_head.Backward(ws->cos_features, ws->d_tau_embed, nullptr, balance);
  state_head.Backward(states, ws->d_head, nullptr, balance);
}

ParamList IqnNet::Params() {
  ParamList params;
  state_head.AppendParams(&params);
  tau_head.AppendParams(&params);
  fc1.AppendParams(&params);
  fc2.AppendParams(&params);
  out.AppendParams(&params);
  return params;
}

double IqnForwardFlops(const NetSpec& spec, int batch, int n_taus) {
  const double b = batch;
  const double rows = static_cast<double>(batch) * n_taus;
  const double h = spec.hidden;
  return 2.0 * b * spec.obs_dim * h          // state head
         + 2.0 * rows * spec.n_cos * h       // tau embedding
         + 2.0 * 2.0 * rows * h * h          // fc1, fc2
         + 2.0 * rows * h * spec.n_actions;  // output
}

}  // namespace engine
