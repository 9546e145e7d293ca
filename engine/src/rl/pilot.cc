#include "engine/rl/pilot.h"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace engine {

namespace {
int HistoryLength(int obs_dim) {
  assert(obs_dim % kObsDim == 0 && obs_dim / kObsDim >= 1 && obs_dim / kObsDim <= kMaxObsHistory);
  return obs_dim / kObsDim;
}
}  // namespace

Pilot::Pilot(const IqnNet* iqn, const PilotConfig& config)
    : iqn_(iqn), config_(config), ewaf_(config.ewaf), history_(HistoryLength(iqn->spec().obs_dim)) {
  Allocate();
}

Pilot::Pilot(const DqnNet* dqn, const PilotConfig& config)
    : dqn_(dqn), config_(config), ewaf_(config.ewaf), history_(HistoryLength(dqn->spec().obs_dim)) {
  Allocate();
}

void Pilot::Allocate() {
  // A shared balance, not one of the pilot's own: a copied Pilot must not point into the one it
  // was copied from.
  CoreBalance* split = config_.threads > 1 ? EvenSplit(config_.threads) : nullptr;
  iqn_ws_.balance = split;
  dqn_ws_.balance = split;
  const int obs_dim = iqn_ ? iqn_->spec().obs_dim : dqn_->spec().obs_dim;
  state_.resize(1, obs_dim);
  if (iqn_) {
    rtv_taus_ = RtvTaus(config_.rtv_levels);
    const int n_rtv = config_.with_rtv ? static_cast<int>(rtv_taus_.size()) : 0;
    taus_.resize(1, config_.k_policy + n_rtv);
    // The RTV taus are fixed; they sit after the K CVaR samples in one forward pass.
    for (int i = 0; i < n_rtv; ++i) taus_(0, config_.k_policy + i) = rtv_taus_[i];
    if (config_.with_rtv) {
      decision_.taus = rtv_taus_;
      decision_.quantiles.assign(static_cast<size_t>(kNumActions) * n_rtv, 0.0f);
    }
  }
  ResetEpisode();
}

void Pilot::ResetEpisode() {
  ewaf_.Reset();
  history_started_ = false;
  decision_.next_alpha = alpha();
}

float Pilot::alpha() const { return config_.adaptive ? ewaf_.alpha() : config_.alpha; }

void Pilot::set_fixed_alpha(float alpha) {
  config_.adaptive = false;
  config_.alpha = alpha;
}

void Pilot::set_adaptive(bool adaptive) {
  if (adaptive && !config_.adaptive) ewaf_.Reset();
  config_.adaptive = adaptive;
}

void Pilot::set_eta(float eta) {
  config_.ewaf.eta = eta;
  ewaf_.set_eta(eta);
}

const Decision& Pilot::Decide(const Observation& obs, Rng* rng) {
  if (history_started_) {
    history_.Push(obs);
  } else {
    history_.Reset(obs);
    history_started_ = true;
  }
  return DecideOnInput(history_.data(), rng);
}

const Decision& Pilot::DecideOnInput(const float* input, Rng* rng) {
  for (int d = 0; d < input_dim(); ++d) state_(0, d) = input[d];
  Decision& out = decision_;
  if (dqn_) {
    dqn_->Forward(state_, &dqn_ws_);
    for (int a = 0; a < kNumActions; ++a) out.q[a] = dqn_ws_.q(0, a);
    out.alpha = 1.0f;
    out.rtv = 0.0f;
  } else {
    const float alpha_now = alpha();
    const int k = config_.k_policy;
    for (int j = 0; j < k; ++j) taus_(0, j) = alpha_now * rng->Uniform01f();
    iqn_->Forward(state_, taus_, &iqn_ws_);
    const Matrix& z = iqn_ws_.quantiles;
    const float inv_k = 1.0f / static_cast<float>(k);
    for (int a = 0; a < kNumActions; ++a) out.q[a] = z.col(a).head(k).sum() * inv_k;
    out.alpha = alpha_now;
    out.rtv = 0.0f;
  }
  out.finite = std::all_of(out.q.begin(), out.q.end(), [](float v) { return std::isfinite(v); });
  out.action = static_cast<int>(std::max_element(out.q.begin(), out.q.end()) - out.q.begin());
  out.velocity_mps = ActionVelocity(out.action, config_.v_max_mps);
  if (iqn_ && config_.with_rtv) {
    const int n = static_cast<int>(rtv_taus_.size());
    const int k = config_.k_policy;
    const Matrix& z = iqn_ws_.quantiles;
    for (int a = 0; a < kNumActions; ++a)
      for (int i = 0; i < n; ++i) out.quantiles[static_cast<size_t>(a) * n + i] = z(k + i, a);
    out.rtv = Rtv(&out.quantiles[static_cast<size_t>(out.action) * n], config_.rtv_levels,
                  config_.rtv_formula);
    if (config_.adaptive) ewaf_.Update(out.rtv);
  }
  out.next_alpha = alpha();
  return out;
}

}  // namespace engine
