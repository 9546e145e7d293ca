#include "engine/rl/learner.h"

#include <algorithm>
#include <cmath>

#include "engine/rl/model.h"

namespace engine {
namespace {

float HuberGrad(float delta, float kappa) { return std::clamp(delta, -kappa, kappa); }

void FillUniformTaus(Rng* rng, Matrix* taus) {
  float* p = taus->data();
  for (Eigen::Index i = 0; i < taus->size(); ++i) p[i] = rng->Uniform01f();
}

// What the IQN and DQN learners share: online and target networks (the target starts as a copy),
// Adam, their workspaces, and the core balance that both networks' passes follow (it measures the
// cores, not a layer).
template <class Net, class Workspace>
class NetLearner : public Learner {
 public:
  NetLearner(const TrainConfig& config, Rng* init_rng)
      : config_(config),
        online_(config.net),
        target_(config.net),
        balance_(config.threads, config.balance_threads) {
    online_ws_.balance = &balance_;
    target_ws_.balance = &balance_;
    online_.Init(init_rng);
    CopyParams(online_.Params(), target_.Params());
    adam_ = Adam(config.adam, online_.Params());
  }

  ParamList OnlineParams() override { return online_.Params(); }
  ParamList TargetParams() override { return target_.Params(); }
  Adam& optimizer() override { return adam_; }
  CoreBalance& balance() override { return balance_; }
  Pilot MakePilot(const PilotConfig& config) const override { return Pilot(&online_, config); }

 protected:
  // Clips the online gradients, steps Adam and soft-updates the target; returns the gradient
  // norm before clipping.
  float ApplyGradients() {
    const ParamList params = online_.Params();
    const float norm = ClipGradNorm(params, config_.grad_clip_norm, config_.threads);
    adam_.StepWithSoftUpdate(target_.Params(), config_.target_update_tau, config_.threads);
    return norm;
  }

  TrainConfig config_;
  Net online_, target_;
  CoreBalance balance_;
  Adam adam_;
  Workspace online_ws_, target_ws_;
};

class IqnLearner final : public NetLearner<IqnNet, IqnWorkspace> {
 public:
  using NetLearner::NetLearner;

  LearnStats Learn(const ReplayBatch& batch, Rng* rng) override {
    const int b_size = static_cast<int>(batch.states.rows());
    const int n = config_.n_taus;
    const int n_target = config_.n_target_taus;
    const int n_actions = config_.net.n_actions;
    EnsureShape(&taus_, b_size, n);
    EnsureShape(&target_taus_, b_size, n_target);
    EnsureShape(&pred_, b_size, n);
    EnsureShape(&target_values_, b_size, n_target);
    EnsureShape(&d_quantiles_, static_cast<Eigen::Index>(b_size) * n, n_actions);

    // Training samples plain taus (risk-neutral learning); CVaR only shapes acting.
    FillUniformTaus(rng, &taus_);
    FillUniformTaus(rng, &target_taus_);

    if (config_.target_rule == TargetRule::kCvarAlpha) SelectCvarActions(batch, rng);

    // Each product uses the learn threads. Running the two forwards side by side on one thread
    // each was slower (docs/architecture.md, Threads), so they run one after the other.
    target_.Forward(batch.next_states, target_taus_, &target_ws_);
    online_.Forward(batch.states, taus_, &online_ws_);

    const Matrix& zt = target_ws_.quantiles;  // (B*N') x A
    for (int b = 0; b < b_size; ++b) {
      const float scale = batch.discount[b] * batch.not_done[b];
      const auto rows = zt.middleRows(static_cast<Eigen::Index>(b) * n_target, n_target);
      if (config_.target_rule == TargetRule::kCvarAlpha) {
        for (int j = 0; j < n_target; ++j)
          target_values_(b, j) = batch.rewards[b] + scale * rows(j, cvar_actions_[b]);
      } else if (config_.target_rule == TargetRule::kArgmaxMean) {
        Eigen::Index best = 0;
        rows.colwise().sum().maxCoeff(&best);
        for (int j = 0; j < n_target; ++j)
          target_values_(b, j) = batch.rewards[b] + scale * rows(j, best);
      } else {
        for (int j = 0; j < n_target; ++j)
          target_values_(b, j) = batch.rewards[b] + scale * rows.row(j).maxCoeff();
      }
    }

    const Matrix& z = online_ws_.quantiles;
    for (int b = 0; b < b_size; ++b)
      for (int i = 0; i < n; ++i)
        pred_(b, i) = z(static_cast<Eigen::Index>(b) * n + i, batch.actions[b]);

    LearnStats stats;
    stats.loss =
        QuantileHuberLoss(pred_, target_values_, taus_, config_.kappa, config_.loss_norm, &d_pred_);
    d_quantiles_.setZero();
    for (int b = 0; b < b_size; ++b)
      for (int i = 0; i < n; ++i)
        d_quantiles_(static_cast<Eigen::Index>(b) * n + i, batch.actions[b]) = d_pred_(b, i);
    online_.Backward(batch.states, d_quantiles_, &online_ws_);
    stats.grad_norm = ApplyGradients();
    return stats;
  }

  void ExportWeights(Model* model) const override {
    model->info.algo = Algo::kIqn;
    model->info.net = config_.net;
    model->iqn = online_;
  }

 private:
  // a*_b = argmax_a of the CVaR_alpha_b mean of the target net at s'_b, from N' taus alpha_b u.
  // One more target forward per step; its own tau draw, so the value taus stay plain.
  void SelectCvarActions(const ReplayBatch& batch, Rng* rng) {
    const int b_size = static_cast<int>(batch.states.rows());
    const int n_target = config_.n_target_taus;
    EnsureShape(&select_taus_, b_size, n_target);
    cvar_actions_.resize(b_size);
    for (int b = 0; b < b_size; ++b)
      for (int j = 0; j < n_target; ++j) select_taus_(b, j) = batch.alpha[b] * rng->Uniform01f();
    target_.Forward(batch.next_states, select_taus_, &target_ws_);
    for (int b = 0; b < b_size; ++b) {
      Eigen::Index best = 0;
      target_ws_.quantiles.middleRows(static_cast<Eigen::Index>(b) * n_target, n_target)
          .colwise()
          .sum()
          .maxCoeff(&best);
      cvar_actions_[b] = static_cast<int>(best);
    }
  }

  Matrix taus_, target_taus_, select_taus_, pred_, target_values_, d_pred_, d_quantiles_;
  std::vector<int> cvar_actions_;
};

class DqnLearner final : public NetLearner<DqnNet, DqnWorkspace> {
 public:
  using NetLearner::NetLearner;

  LearnStats Learn(const ReplayBatch& batch, Rng* /*rng*/) override {
    const int b_size = static_cast<int>(batch.states.rows());
    EnsureShape(&d_q_, b_size, config_.net.n_actions);
    target_.Forward(batch.next_states, &target_ws_);
    online_.Forward(batch.states, &online_ws_);
    d_q_.setZero();
    LearnStats stats;
    const float kappa = 1.0f;
    const float inv_b = 1.0f / static_cast<float>(b_size);
    for (int b = 0; b < b_size; ++b) {
      const float target =
          batch.rewards[b] + batch.discount[b] * batch.not_done[b] * target_ws_.q.row(b).maxCoeff();
      const float delta = target - online_ws_.q(b, batch.actions[b]);
      stats.loss += Huber(delta, kappa) * inv_b;
      d_q_(b, batch.actions[b]) = -HuberGrad(delta, kappa) * inv_b;
    }
    online_.Backward(batch.states, d_q_, &online_ws_);
    stats.grad_norm = ApplyGradients();
    return stats;
  }

  void ExportWeights(Model* model) const override {
    model->info.algo = Algo::kDqn;
    model->info.net = config_.net;
    model->dqn = online_;
  }

 private:
  Matrix d_q_;
};

}  // namespace

std::unique_ptr<Learner> MakeLearner(const TrainConfig& config, Rng* init_rng) {
  if (config.algo == Algo::kDqn) return std::make_unique<DqnLearner>(config, init_rng);
  return std::make_unique<IqnLearner>(config, init_rng);
}

double IqnLearnStepFlops(const TrainConfig& config) {
  const double fwd = IqnForwardFlops(config.net, config.batch_size, config.n_taus);
  // The CVaR-alpha rule runs the target net twice: once to choose a*, once for the values.
  const double target = IqnForwardFlops(config.net, config.batch_size, config.n_target_taus) *
                        (config.target_rule == TargetRule::kCvarAlpha ? 2.0 : 1.0);
  // Backward: two products per hidden/output layer (dW and dX), one (dW) for the two heads.
  const double rows = static_cast<double>(config.batch_size) * config.n_taus;
  const double h = config.net.hidden;
  const double bwd =
      2.0 * rows * (2.0 * (h * h * 2 + h * config.net.n_actions) + h * config.net.n_cos) +
      2.0 * config.batch_size * config.net.obs_dim * h;
  return fwd + bwd + target;
}

}  // namespace engine
