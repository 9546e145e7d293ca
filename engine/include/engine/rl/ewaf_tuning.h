// Choosing the EWAF step size eta and bound b from evaluation: every (eta, b) of a grid runs as
// an ART-IQN agent on the same seeded environments, for each model, and the grid is ranked by
// success rate pooled over models and n_obs (then lower collision rate, then nearness to the
// default setting: the paper's eta = 0.5, b = 9, or the reference's eta = 2). Use a suite seed
// other than the Table II one: tuning on the evaluation environments would flatter the result.
#pragma once

#include <functional>
#include <vector>

#include "engine/rl/evaluator.h"
#include "engine/status.h"

namespace engine {

struct EwafScore {
  float eta = 0.5f;
  float b = 9.0f;
  int episodes = 0;  // pooled over models and n_obs
  double success_rate = 0.0, collision_rate = 0.0, timeout_rate = 0.0;
  std::vector<double> success_by_model;  // pooled over n_obs
};

struct EwafTuningConfig {
  EvalConfig eval;  // environments (seed, n_obs, episodes) and worker threads
  std::vector<float> etas = {0.1f, 0.25f, 0.5f, 1.0f, 2.0f, 4.0f};
  std::vector<float> bs = {4.0f, 9.0f, 19.0f};
};

// One score per (eta, b), eta-major. `base` carries K, the RTV formula and the EWAF variant.
StatusOr<std::vector<EwafScore>> ScoreEwafGrid(
    const EwafTuningConfig& config, const std::vector<const Model*>& models,
    const PilotConfig& base, const std::function<void(const EpisodeRecord&)>& on_episode = {});

// Index of the best score by the rule above; scores must not be empty. Ties on success and
// collisions go to the candidate nearest (in log eta and log b) to the default.
size_t PickBestEwaf(const std::vector<EwafScore>& scores, float default_eta = 0.5f,
                    float default_b = 9.0f);

// The adoption rule: a chosen setting replaces the default only if it solves more of a second
// held-out suite (the check) than the default does there. Choosing and checking on different
// environments keeps a lucky grid winner from becoming the default.
bool EwafChoiceHelps(const EwafScore& chosen_on_check, const EwafScore& default_on_check);

}  // namespace engine
