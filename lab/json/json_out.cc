#include "lab/json/json_out.h"

#include <cmath>

namespace json_out {

using nlohmann::json;

json Num(double value) { return std::isfinite(value) ? json(value) : json(nullptr); }

namespace {
json Ci(const engine::Interval& ci) { return json::array({ci.lo, ci.hi}); }
json F(float v) { return Num(static_cast<double>(v)); }
json SplitJson(const engine::EvalRow::Split& s) {
  return {{"episodes", s.episodes},
          {"successes", s.successes},
          {"collisions", s.collisions},
          {"timeouts", s.timeouts},
          {"success_rate", Num(s.success_rate)},
          {"collision_rate", Num(s.collision_rate)},
          {"timeout_rate", Num(s.timeout_rate)},
          {"success_ci", Ci(s.success_ci)},
          {"collision_ci", Ci(s.collision_ci)},
          {"timeout_ci", Ci(s.timeout_ci)}};
}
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
          {"eta_s", Num(e.eta_s)},
          {"start_level", e.start_level >= 0.0f ? F(e.start_level) : json(nullptr)}};
}

json HeldoutEventJson(const engine::HeldoutEvent& e) {
  json out = {{"type", "heldout"}, {"frames", e.frames},   {"episode", e.episode},
              {"agent", e.agent},  {"seconds", e.seconds}, {"rows", json::array()}};
  for (const engine::EvalRow& r : e.rows) {
    out["rows"].push_back(EvalRowJson(r));
    // Flat copies, so the store can keep them as metrics at step = episode.
    const std::string n = std::to_string(r.n_obs);
    out["success_n" + n] = Num(r.success_rate);
    out["collision_n" + n] = Num(r.collision_rate);
    out["timeout_n" + n] = Num(r.timeout_rate);
  }
  return out;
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
          {"nav_time_sd", Num(row.nav_time_sd)},
          {"successes", row.successes},
          {"detours", row.detours},
          {"detour_share", Num(row.detour_share)},
          {"unseen_collisions", row.unseen_collisions},
          {"line_blocked", SplitJson(row.line_blocked)},
          {"line_free", SplitJson(row.line_free)}};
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
          {"mean_rtv", F(e.mean_rtv)},
          {"line_blocked", e.line_blocked},
          {"unseen_collision", e.unseen_collision},
          {"max_deviation_m", F(e.max_deviation_m)}};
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

}  // namespace json_out
