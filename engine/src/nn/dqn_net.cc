#include "engine/nn/dqn_net.h"

#include <cassert>

namespace engine {

DqnNet::DqnNet(const NetSpec& spec)
    : state_head(spec.obs_dim, spec.hidden),
      fc1(spec.hidden, spec.hidden),
      fc2(spec.hidden, spec.hidden),
      out(spec.hidden, spec.n_actions),
      spec_(spec) {}

void DqnNet::Init(Rng* rng) {
  state_head.InitPytorchDefault(rng);
  fc1.InitPytorchDefault(rng);
  fc2.InitPytorchDefault(rng);
  out.InitPytorchDefault(rng);
}

void DqnNet::Forward(const Matrix& states, DqnWorkspace* ws) const {
  assert(states.cols() == spec_.obs_dim);
  CoreBalance* balance = ws->balance;
  state_head.ForwardRelu(states, &ws->head, balance);
  fc1.ForwardRelu(ws->head, &ws->hidden1, balance);
  fc2.ForwardRelu(ws->hidden1, &ws->hidden2, balance);
  out.Forward(ws->hidden2, &ws->q, balance);
}

void DqnNet::Backward(const Matrix& states, const Matrix& d_q, DqnWorkspace* ws) {
  assert(d_q.rows() == states.rows() && d_q.cols() == spec_.n_actions);
  CoreBalance* balance = ws->balance;
  out.Backward(ws->hidden2, d_q, &ws->d_hidden2, balance);
  ReluBackwardInPlace(ws->hidden2, &ws->d_hidden2, balance);
  fc2.Backward(ws->hidden1, ws->d_hidden2, &ws->d_hidden1, balance);
  ReluBackwardInPlace(ws->hidden1, &ws->d_hidden1, balance);
  fc1.Backward(ws->head, ws->d_hidden1, &ws->d_head, balance);
  ReluBackwardInPlace(ws->head, &ws->d_head, balance);
  state_head.Backward(states, ws->d_head, nullptr, balance);  // the states need no gradient
}

ParamList DqnNet::Params() {
  ParamList params;
  state_head.AppendParams(&params);
  fc1.AppendParams(&params);
  fc2.AppendParams(&params);
  out.AppendParams(&params);
  return params;
}

}  // namespace engine
