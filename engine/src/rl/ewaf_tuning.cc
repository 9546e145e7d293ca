#include "engine/rl/ewaf_tuning.h"

#include <cmath>
#include <cstdio>

namespace engine {

StatusOr<std::vector<EwafScore>> ScoreEwafGrid(
    const EwafTuningConfig& config, const std::vector<const Model*>& models,
    const PilotConfig& base, const std::function<void(const EpisodeRecord&)>& on_episode) {
  if (models.empty()) return Status::InvalidArgument("models", "needs at least one IQN model");
  if (config.etas.empty()) return Status::InvalidArgument("etas", "needs at least one value");
  if (config.bs.empty()) return Status::InvalidArgument("bs", "needs at least one value");
  for (float eta : config.etas) {
    if (!(eta >= 0.0f && eta <= 100.0f))
      return Status::InvalidArgument("etas", "every eta must be in [0, 100]");
  }
  for (float b : config.bs) {
    if (!(b > 0.0f && b <= 1000.0f))
      return Status::InvalidArgument("bs", "every b must be in (0, 1000]");
  }
  std::vector<EwafScore> scores;
  std::vector<AgentSpec> agents;
  for (float eta : config.etas) {
    for (float b : config.bs) {
      EwafScore s;
      s.eta = eta;
      s.b = b;
      scores.push_back(s);
    }
  }
  std::vector<int> successes(scores.size(), 0), collisions(scores.size(), 0),
      timeouts(scores.size(), 0);
  for (const Model* model : models) {
    if (model == nullptr || model->info.algo != Algo::kIqn)
      return Status::InvalidArgument("models", "every model must be an IQN model");
    agents.clear();
    for (const EwafScore& s : scores) {
      char name[64];
      std::snprintf(name, sizeof(name), "ART(eta=%g,b=%g)", static_cast<double>(s.eta),
                    static_cast<double>(s.b));
      AgentSpec a{name, AgentKind::kArt, model, base};
      a.pilot.ewaf.eta = s.eta;
      a.pilot.ewaf.b = s.b;
      agents.push_back(a);
    }
    StatusOr<EvalResult> result = RunEvaluation(config.eval, agents, on_episode);
    if (!result.ok()) return result.status();
    std::vector<int> model_successes(scores.size(), 0), model_episodes(scores.size(), 0);
    for (const EpisodeRecord& e : result->episodes) {
      const auto i = static_cast<size_t>(e.agent);
      ++model_episodes[i];
      if (e.outcome == Outcome::kGoal) ++model_successes[i];
      if (e.outcome == Outcome::kCollision) ++collisions[i];
      if (e.outcome == Outcome::kTimeout) ++timeouts[i];
    }
    for (size_t i = 0; i < scores.size(); ++i) {
      successes[i] += model_successes[i];
      scores[i].episodes += model_episodes[i];
      scores[i].success_by_model.push_back(
          model_episodes[i] > 0 ? static_cast<double>(model_successes[i]) / model_episodes[i]
                                : 0.0);
    }
  }
  for (size_t i = 0; i < scores.size(); ++i) {
    const double n = std::max(1, scores[i].episodes);
    scores[i].success_rate = successes[i] / n;
    scores[i].collision_rate = collisions[i] / n;
    scores[i].timeout_rate = timeouts[i] / n;
  }
  return scores;
}

size_t PickBestEwaf(const std::vector<EwafScore>& scores, float default_eta, float default_b) {
  // Distance from the default in log space, so eta 0.25 and 1.0 are equally far from 0.5.
  const double eta0 = static_cast<double>(default_eta) + 1e-6;
  const double b0 = static_cast<double>(default_b);
  const auto distance = [eta0, b0](const EwafScore& s) {
    return std::fabs(std::log((static_cast<double>(s.eta) + 1e-6) / eta0)) +
           std::fabs(std::log(static_cast<double>(s.b) / b0));
  };
  size_t best = 0;
  for (size_t i = 1; i < scores.size(); ++i) {
    const EwafScore& c = scores[i];
    const EwafScore& b = scores[best];
    if (c.success_rate != b.success_rate) {
      if (c.success_rate > b.success_rate) best = i;
    } else if (c.collision_rate != b.collision_rate) {
      if (c.collision_rate < b.collision_rate) best = i;
    } else if (distance(c) < distance(b)) {
      best = i;
    }
  }
  return best;
}

bool EwafChoiceHelps(const EwafScore& chosen_on_check, const EwafScore& default_on_check) {
  const bool same =
      chosen_on_check.eta == default_on_check.eta && chosen_on_check.b == default_on_check.b;
  return !same && chosen_on_check.success_rate > default_on_check.success_rate;
}

}  // namespace engine
