// IqnNet: the implicit quantile network Z_theta(s, a; tau).
//   h   = ReLU(W_s s + b_s)                      state head, obs_dim -> hidden
//   phi = ReLU(W_t cos(pi i tau) + b_t)          tau embedding, n_cos -> hidden, i = 0..n_cos-1
//   z   = h (.) phi                              elementwise product (h broadcast over taus)
//   z   = ReLU(W_1 z + b_1); z = ReLU(W_2 z + b_2)
//   Z   = W_o z + b_o                            hidden -> n_actions
// Parameters live in the net; activations live in an IqnWorkspace so one net can serve the
// learner (B*N rows) and the pilot (K rows) without reallocating. Not thread-safe per workspace.
#pragma once

#include "engine/nn/linear.h"
#include "engine/nn/net_spec.h"
#include "engine/nn/tensor.h"
#include "engine/rng.h"

namespace engine {

struct IqnWorkspace {
  // Forward activations (rows = batch * n_taus unless noted).
  Matrix cos_features;  // (rows x n_cos)
  Matrix head;          // (batch x hidden), after ReLU
  Matrix tau_embed;     // (rows x hidden), after ReLU
  Matrix product;       // (rows x hidden)
  Matrix hidden1;       // (rows x hidden), after ReLU
  Matrix hidden2;       // (rows x hidden), after ReLU
  Matrix quantiles;     // (rows x n_actions): the output
  // Backward scratch.
  Matrix d_hidden2, d_hidden1, d_product, d_tau_embed, d_head;
  int batch = 0;
  int n_taus = 0;
  CoreBalance* balance = nullptr;  // the passes' threads and how they split; null = one thread
};

class IqnNet {
 public:
  IqnNet() = default;
  explicit IqnNet(const NetSpec& spec);
  void Init(Rng* rng);  // PyTorch-default initialisation of every layer, in layer order

  // states: (batch x obs_dim); taus: (batch x n_taus). Result in ws->quantiles, row b*n_taus+j
  // holding Z(s_b, . ; taus(b, j)).
  void Forward(const Matrix& states, const Matrix& taus, IqnWorkspace* ws) const;
  // d_quantiles: dL/dZ, same shape as ws->quantiles of the last Forward with this workspace.
  // Overwrites every parameter gradient.
  void Backward(const Matrix& states, const Matrix& d_quantiles, IqnWorkspace* ws);

  ParamList Params();
  const NetSpec& spec() const { return spec_; }

  Linear state_head, tau_head, fc1, fc2, out;

 private:
  NetSpec spec_;
  RowVector cos_freqs_;  // pi * i, i = 0..n_cos-1: the cosine frequencies, fixed by the spec
};

// Floating-point operations of one forward over `rows` (state, tau) rows (multiply-add = 2).
double IqnForwardFlops(const NetSpec& spec, int batch, int n_taus);

}  // namespace engine
