// TrainConfig: everything a training run is made of (environment, network, learning rule,
// schedule), with the paper's values as defaults and the reference code's in a preset. The
// same keys are accepted from JSON (CLI --config, server job configs); see config_json.h.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "engine/env/env_config.h"
#include "engine/nn/net_spec.h"
#include "engine/nn/optim.h"
#include "engine/nn/quantile_huber.h"
#include "engine/rl/risk.h"
#include "engine/status.h"

namespace engine {

enum class Algo { kIqn = 0, kDqn = 1 };
const char* AlgoName(Algo algo);

enum class TargetRule {
  kArgmaxMean = 0,  // standard IQN: a* = argmax_a mean_j Z'(s', a; tau'_j), then Z'(s', a*; tau'_j)
  kPerTauMax = 1,   // the reference: max over actions taken separately for every tau'_j
  // The action the transition's own policy takes: a* = argmax_a mean_j Z'(s', a; alpha u_j),
  // u_j ~ U[0,1), with the alpha its episode acted with; then Z'(s', a*; tau'_j) at plain taus.
  // The distribution learnt is then the return of acting risk-averse where alpha was low.
  kCvarAlpha = 2,
};

struct TrainConfig {
  std::string preset = "paper";
  Algo algo = Algo::kIqn;
  EnvConfig env;
  NetSpec net;
  AdamConfig adam;          // lr = 2e-4
  int64_t frames = 100000;  // environment steps in the whole run
  uint64_t seed = 1;
  int batch_size = 32;          // B
  int replay_capacity = 50000;  // E
  float gamma = 0.99f;
  int n_taus = 16;         // N: current-quantile samples per transition
  int n_target_taus = 16;  // N': target samples
  int k_policy = 64;       // K: CVaR samples per decision
  int rtv_levels = 16;     // RTV uses taus i / rtv_levels, i = 1..rtv_levels/2
  RtvFormula rtv_formula = RtvFormula::kPaper;
  float kappa = 1.0f;
  LossNorm loss_norm = LossNorm::kPaper;
  TargetRule target_rule = TargetRule::kArgmaxMean;
  float grad_clip_norm = 0.5f;
  float target_update_tau = 0.01f;  // soft update after every learning step
  int learn_every_steps = 1;        // one learning step per environment step
  // Both presets mask the bootstrap at every episode end, timeouts included, as the reference
  // does (the paper is silent). A timeout is not a state of the task (the observation has no
  // clock); true bootstraps through it instead.
  bool bootstrap_on_timeout = false;
  float epsilon_start = 1.0f;
  float epsilon_end = 0.2f;
  float epsilon_decay_fraction = 0.25f;  // linear decay over this fraction of `frames`
  bool cvar_training = true;             // act with CVaR_alpha, alpha ~ U(0, 1] per episode
  float curriculum_success = 0.8f;       // stage 2 once the success rate reaches this
  int curriculum_window = 100;  // success rate over the last N episodes; 0 = cumulative (reference)
  int max_episodes = 0;         // 0 = no limit (the reference stops at 2000)
  int64_t checkpoint_every_frames = 10000;  // at the first episode end past each multiple
  int threads = 2;                          // threads of the learning step and of acting
  // Split the learning step's rows between those threads by each one's measured speed (see
  // CoreBalance); false splits them evenly. The weights are the same either way.
  bool balance_threads = true;

  // Training-protocol levers (docs/reproduction.md, "The lab preset"). Each is off in the paper
  // and reference presets, which stay faithful; off means no extra random draw, so seeds keep
  // their trainings.
  // Potential-based shaping F = gamma Phi(s') - Phi(s), Phi(s) = -c d_g, Phi(terminal) = 0 (Ng,
  // Harada & Russell 1999): it leaves the optimal policy unchanged and tells every step whether
  // it got closer. 0 = off. Added to the stored reward only; returns are reported unshaped.
  float shaping_per_m = 0.0f;
  // n-step returns: a stored transition sums up to n rewards and bootstraps with gamma^m from
  // the state m <= n steps later; never across an episode end. 1 = one-step (the presets).
  int n_step = 1;
  // Far-start curriculum: training starts on a band from near the goal (level 0) out to the
  // evaluation start (level 1); the level moves out by far_start_step each time the success rate
  // over far_start_window episodes since the last move reaches far_start_success. Independent
  // of the obstacle curriculum. Overrides env.train_start while on.
  bool far_start = false;
  int far_start_window = 100;
  float far_start_success = 0.7f;
  float far_start_step = 0.1f;
  // Memory: the network sees the last obs_history observations (obs_history.h), so
  // net.obs_dim = kObsDim * obs_history (the trainer sets it). 1 = the paper's input.
  int obs_history = 1;

  // Held-out check: every heldout_every_frames (at the next episode end), the greedy policy
  // (IQN at alpha 1, or the DQN) flies heldout_episodes fixed-start environments at n_obs 6 and
  // 12 of suite heldout_seed (never Table II's 2022). It reads the networks only, so a training
  // is the same with or without it. 0 = off.
  int64_t heldout_every_frames = 20000;
  int heldout_episodes = 50;
  uint64_t heldout_seed = 4242;

  Status Validate() const;
};

// config with net.obs_dim set from obs_history (what the trainer trains).
TrainConfig WithInputDim(TrainConfig config);

TrainConfig TrainPresetPaper();
TrainConfig TrainPresetReference();
// The reference preset plus the training levers the ablation kept; same environment and task.
TrainConfig TrainPresetLab();
// "paper", "reference" or "lab"; InvalidArgument(field "preset") otherwise.
StatusOr<TrainConfig> TrainPreset(const std::string& name);
std::vector<std::string> TrainPresetNames();  // the names TrainPreset takes

}  // namespace engine
