#include "cli/json_out.h"

#include <cmath>

namespace cli {

using nlohmann::json;

json Num(double value) { return std::isfinite(value) ? json(value) : json(nullptr); }

namespace {
json Ci(const engine::Interval& ci) { return json::array({ci.lo, ci.hi}); }
json F(float v) { return Num(static_cast<double>(v)); }
}  // namespace

json TrainEventJson(const engine::TrainEvent& e) {
  return {{"type", "episode"},
          {"episode", e.episode},
          {"frames", e.frames},
          {"return", F(e.episode_return)},
          {"outcome", engine::OutcomeName(e.outcome)},
          {"steps", e.steps},
          {"alpha", F(e.alpha)},
          {"epsilon", F(e.epsilon)},
          {"loss", F(e.loss)},
          {"stage", e.stage},
          {"success_rate", Num(e.success_rate)},
          {"collision_rate", Num(e.collision_rate)},
          {"timeout_rate", Num(e.timeout_rate)},
          {"frames_per_s", Num(e.frames_per_s)},
          {"elapsed_s", Num(e.elapsed_s)},
          {"eta_s", Num(e.eta_s)}};
}

json EvalRowJson(const engine::EvalRow& row) {
  return {{"agent", row.agent},
          {"n_obs", row.n_obs},
          {"episodes", row.episodes},
          {"return_mean", Num(row.return_mean)},
          {"return_sd", Num(row.return_sd)},
          {"success_rate", Num(row.success_rate)},
          {"collision_rate", Num(row.collision_rate)},
          {"timeout_rate", Num(row.timeout_rate)},
          {"success_ci", Ci(row.success_ci)},
          {"collision_ci", Ci(row.collision_ci)},
          {"timeout_ci", Ci(row.timeout_ci)},
          {"nav_time_s", Num(row.nav_time_s)},
          {"nav_time_sd", Num(row.nav_time_sd)}};
}

json EpisodeJson(const engine::EpisodeRecord& e, const std::string& agent) {
  return {{"agent", agent},
          {"n_obs", e.n_obs},
          {"episode", e.episode},
          {"return", F(e.episode_return)},
          {"outcome", engine::OutcomeName(e.outcome)},
          {"steps", e.steps},
          {"nav_time_s", F(e.nav_time_s)},
          {"mean_alpha", F(e.mean_alpha)},
          {"mean_rtv", F(e.mean_rtv)}};
}

json DecisionJson(const engine::Decision& d) {
  json q = json::array();
  for (float v : d.q) q.push_back(F(v));
  json taus = json::array();
  for (float t : d.taus) taus.push_back(F(t));
  json quantiles = json::array();
  const size_t n = d.taus.size();
  if (n > 0) {
    for (size_t a = 0; a < d.q.size(); ++a) {
      json row = json::array();
      for (size_t i = 0; i < n; ++i) row.push_back(F(d.quantiles[a * n + i]));
      quantiles.push_back(row);
    }
  }
  return {{"action", d.action},
          {"velocity", json::array({F(d.velocity_mps.x), F(d.velocity_mps.y)})},
          {"alpha", F(d.alpha)},
          {"next_alpha", F(d.next_alpha)},
          {"rtv", F(d.rtv)},
          {"finite", d.finite},
          {"q", q},
          {"taus", taus},
          {"quantiles", quantiles}};
}

}  // namespace cli
