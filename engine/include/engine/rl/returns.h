// What a stored transition's reward and bootstrap are made of: potential-based shaping of one
// step, and n-step returns that never cross an episode end.
#pragma once

#include <vector>

#include "engine/rl/replay.h"

namespace engine {

// r + F with F = gamma Phi(s') - Phi(s), Phi(s) = -coef_per_m d_g(s) and Phi = 0 at a terminal
// s' (Ng, Harada & Russell 1999). Over an episode that ends in a terminal state, the discounted
// sum of F telescopes to -Phi(s_0) = coef_per_m d_g(s_0): the same for every policy.
float ShapedReward(float reward, float gamma, float coef_per_m, float goal_dist_m,
                   float next_goal_dist_m, bool next_terminal);

// Turns the steps of one episode into n-step transitions: (s_t, a_t, sum_{k<m} gamma^k r_{t+k},
// s_{t+m}, gamma^m), m = n while the episode goes on and fewer for the last steps, whose
// bootstrap then comes from the episode's last state (masked if that is terminal). With n = 1 it
// stores exactly what the step gave, discount gamma.
class NStepAccumulator {
 public:
  NStepAccumulator(int n, float gamma, int obs_dim);

  // One step of the current episode. Completed transitions go to `replay`; at `episode_end` all
  // pending ones are flushed and the accumulator is empty again. `alpha` is the episode's CVaR
  // alpha, stored with every transition.
  void Add(const float* obs, int action, float reward, const float* next_obs, bool terminal,
           bool episode_end, ReplayBuffer* replay, float alpha = 1.0f);
  // Drops pending steps (an episode cut off by the frame budget).
  void Clear() { pending_ = 0; }
  int pending() const { return pending_; }

 private:
  // Stores the transition of the oldest pending step over `span` steps and drops that step.
  void Emit(int span, const float* last_next_obs, bool terminal, float alpha, ReplayBuffer* replay);

  int n_;
  int obs_dim_;
  std::vector<float> gamma_pow_;  // gamma^0 .. gamma^n by repeated float products
  // A ring of the last n steps' (obs, action, reward).
  std::vector<float> obs_, rewards_;
  std::vector<int> actions_;
  int head_ = 0;  // ring index of the oldest pending step
  int pending_ = 0;
};

}  // namespace engine
