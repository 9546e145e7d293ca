// DqnNet: the DQN baseline on the same trunk as the IQN without the tau embedding:
// ReLU(W_s s) -> ReLU(fc1) -> ReLU(fc2) -> Q (n_actions). Workspace split as in IqnNet.
#pragma once

#include "engine/nn/linear.h"
#include "engine/nn/net_spec.h"
#include "engine/nn/tensor.h"
#include "engine/rng.h"

namespace engine {

struct DqnWorkspace {
  Matrix head, hidden1, hidden2, q;  // (batch x hidden) x3, (batch x n_actions)
  Matrix d_hidden2, d_hidden1, d_head;
  CoreBalance* balance = nullptr;  // the passes' threads and how they split; null = one thread
};

class DqnNet {
 public:
  DqnNet() = default;
  explicit DqnNet(const NetSpec& spec);
  void Init(Rng* rng);
  void Forward(const Matrix& states, DqnWorkspace* ws) const;  // result in ws->q
  void Backward(const Matrix& states, const Matrix& d_q, DqnWorkspace* ws);
  ParamList Params();
  const NetSpec& spec() const { return spec_; }

  Linear state_head, fc1, fc2, out;

 private:
  NetSpec spec_;
};

}  // namespace engine
