#include "engine/rl/train_config.h"

#include <cmath>
#include <string>

#include "engine/rl/evaluator.h"
#include "engine/rl/obs_history.h"

namespace engine {

const char* AlgoName(Algo algo) { return algo == Algo::kIqn ? "iqn" : "dqn"; }

Status TrainConfig::Validate() const {
  ENGINE_RETURN_IF_ERROR(env.Validate());
  ENGINE_RETURN_IF_ERROR(net.Validate());
  if (frames < 1) return Status::InvalidArgument("frames", "must be >= 1");
  if (batch_size < 1) return Status::InvalidArgument("batch_size", "must be >= 1");
  if (replay_capacity < batch_size)
    return Status::InvalidArgument("replay_capacity", "must be >= batch_size");
  if (!(gamma >= 0.0f && gamma <= 1.0f))
    return Status::InvalidArgument("gamma", "must be in [0, 1]");
  if (n_taus < 1) return Status::InvalidArgument("n_taus", "must be >= 1");
  if (n_target_taus < 1) return Status::InvalidArgument("n_target_taus", "must be >= 1");
  if (k_policy < 1) return Status::InvalidArgument("k_policy", "must be >= 1");
  if (rtv_levels < 2 || rtv_levels % 2 != 0)
    return Status::InvalidArgument("rtv_levels", "must be an even number >= 2");
  if (!(kappa > 0.0f)) return Status::InvalidArgument("kappa", "must be > 0");
  if (!(adam.lr > 0.0f) || !std::isfinite(adam.lr))
    return Status::InvalidArgument("adam.lr", "must be a finite number > 0");
  if (!(grad_clip_norm > 0.0f)) return Status::InvalidArgument("grad_clip_norm", "must be > 0");
  if (!(target_update_tau >= 0.0f && target_update_tau <= 1.0f))
    return Status::InvalidArgument("target_update_tau", "must be in [0, 1]");
  if (learn_every_steps < 1) return Status::InvalidArgument("learn_every_steps", "must be >= 1");
  if (!(epsilon_end >= 0.0f && epsilon_end <= epsilon_start && epsilon_start <= 1.0f))
    return Status::InvalidArgument("epsilon_end",
                                   "must satisfy 0 <= epsilon_end <= epsilon_start <= 1");
  if (!(epsilon_decay_fraction >= 0.0f && epsilon_decay_fraction <= 1.0f))
    return Status::InvalidArgument("epsilon_decay_fraction", "must be in [0, 1]");
  if (curriculum_window < 0) return Status::InvalidArgument("curriculum_window", "must be >= 0");
  if (max_episodes < 0) return Status::InvalidArgument("max_episodes", "must be >= 0");
  if (checkpoint_every_frames < 1)
    return Status::InvalidArgument("checkpoint_every_frames", "must be >= 1");
  if (threads < 1 || threads > 64) return Status::InvalidArgument("threads", "must be in [1, 64]");
  if (!std::isfinite(shaping_per_m) || shaping_per_m < 0.0f)
    return Status::InvalidArgument("shaping_per_m", "must be a finite number >= 0");
  if (n_step < 1 || n_step > 64) return Status::InvalidArgument("n_step", "must be in [1, 64]");
  if (far_start_window < 1) return Status::InvalidArgument("far_start_window", "must be >= 1");
  if (!(far_start_success >= 0.0f && far_start_success <= 1.0f))
    return Status::InvalidArgument("far_start_success", "must be in [0, 1]");
  if (!(far_start_step > 0.0f && far_start_step <= 1.0f))
    return Status::InvalidArgument("far_start_step", "must be in (0, 1]");
  if (obs_history < 1 || obs_history > kMaxObsHistory)
    return Status::InvalidArgument("obs_history",
                                   "must be in [1, " + std::to_string(kMaxObsHistory) + "]");
  if (net.obs_dim != kObsDim && net.obs_dim != kObsDim * obs_history)
    return Status::InvalidArgument("net.obs_dim", "must be kObsDim * obs_history");
  if (heldout_every_frames < 0)
    return Status::InvalidArgument("heldout_every_frames", "must be >= 0 (0 = off)");
  if (heldout_episodes < 1 || heldout_episodes > 1000)
    return Status::InvalidArgument("heldout_episodes", "must be in [1, 1000]");
  if (heldout_seed == kTable2SuiteSeed)
    return Status::InvalidArgument(
        "heldout_seed", "must not be Table II's suite seed 2022 (held out means unseen)");
  return Status::Ok();
}

TrainConfig WithInputDim(TrainConfig config) {
  config.net.obs_dim = kObsDim * config.obs_history;
  return config;
}

TrainConfig TrainPresetPaper() { return TrainConfig{}; }

TrainConfig TrainPresetReference() {
  TrainConfig c;
  c.preset = "reference";
  c.env = PresetReference();
  c.replay_capacity = 60000;
  c.n_taus = 8;
  c.n_target_taus = 8;
  c.k_policy = 32;
  c.rtv_formula = RtvFormula::kReference;
  c.loss_norm = LossNorm::kReference;
  c.target_rule = TargetRule::kPerTauMax;
  c.curriculum_window = 0;  // cumulative success ratio
  c.max_episodes = 2000;
  return c;
}

TrainConfig TrainPresetLab() {
  // The reference protocol on the reference environment, with the levers the ablation kept
  // (docs/reproduction.md, "The lab preset"): one learning step per 5 frames (the paper's D),
  // 3-step returns, the last two observations as input, no episode cap.
  TrainConfig c = TrainPresetReference();
  c.preset = "lab";
  c.frames = 200000;
  c.max_episodes = 0;
  c.learn_every_steps = 5;
  c.n_step = 3;
  c.obs_history = 2;
  return c;
}

std::vector<std::string> TrainPresetNames() { return {"paper", "reference", "lab"}; }

StatusOr<TrainConfig> TrainPreset(const std::string& name) {
  if (name == "paper") return TrainPresetPaper();
  if (name == "reference") return TrainPresetReference();
  if (name == "lab") return TrainPresetLab();
  return Status::InvalidArgument(
      "preset", "must be \"paper\", \"reference\" or \"lab\", got \"" + name + "\"");
}

}  // namespace engine
