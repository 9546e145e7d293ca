#include "engine/rl/returns.h"

#include <algorithm>

namespace engine {

float ShapedReward(float reward, float gamma, float coef_per_m, float goal_dist_m,
                   float next_goal_dist_m, bool next_terminal) {
  const float phi = -coef_per_m * goal_dist_m;
  const float next_phi = next_terminal ? 0.0f : -coef_per_m * next_goal_dist_m;
  return reward + (gamma * next_phi - phi);
}

NStepAccumulator::NStepAccumulator(int n, float gamma, int obs_dim)
    : n_(n),
      obs_dim_(obs_dim),
      gamma_pow_(static_cast<size_t>(n) + 1),
      obs_(static_cast<size_t>(n) * obs_dim),
      rewards_(n),
      actions_(n) {
  gamma_pow_[0] = 1.0f;
  // gamma^1 is gamma itself, so a one-step transition stores exactly config.gamma.
  for (int k = 1; k <= n; ++k) gamma_pow_[k] = k == 1 ? gamma : gamma_pow_[k - 1] * gamma;
}

void NStepAccumulator::Emit(int span, const float* last_next_obs, bool terminal, float alpha,
                            ReplayBuffer* replay) {
  // The oldest pending step and the span - 1 after it; summed forward so a one-step return is
  // the step's reward exactly.
  float ret = rewards_[head_];
  for (int k = 1; k < span; ++k) ret += gamma_pow_[k] * rewards_[(head_ + k) % n_];
  replay->Add(&obs_[static_cast<size_t>(head_) * obs_dim_], actions_[head_], ret, last_next_obs,
              terminal, gamma_pow_[span], alpha);
  head_ = (head_ + 1) % n_;
  --pending_;
}

void NStepAccumulator::Add(const float* obs, int action, float reward, const float* next_obs,
                           bool terminal, bool episode_end, ReplayBuffer* replay, float alpha) {
  const int slot = (head_ + pending_) % n_;
  std::copy(obs, obs + obs_dim_, obs_.begin() + static_cast<std::ptrdiff_t>(slot) * obs_dim_);
  actions_[slot] = action;
  rewards_[slot] = reward;
  ++pending_;
  if (episode_end) {
    // Every pending step bootstraps from this episode's last state, with what is left of n.
    while (pending_ > 0) Emit(pending_, next_obs, terminal, alpha, replay);
    head_ = 0;
    return;
  }
  if (pending_ == n_) Emit(n_, next_obs, false, alpha, replay);
}

}  // namespace engine
