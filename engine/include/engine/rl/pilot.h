// Pilot: turns one observation into one decision. It is the single policy object shared by
// training (acting), the evaluator and live flights, so all three act identically.
//   IQN: K taus ~ U[0, alpha] -> CVaR_alpha mean per action -> argmax; RTV of the chosen action
//        at the fixed taus i/N; with ART on, EWAF turns the RTV into the next step's alpha.
//   DQN: argmax of Q.
// A Pilot reads a network it does not own (the net must outlive it) and owns its buffers, so
// Decide() does not allocate. Not thread-safe: one Pilot per thread.
// A network whose input is obs_dim = L * kObsDim sees the last L observations (obs_history.h):
// Decide() keeps them, so call it once per step and ResetEpisode() at every start.
#pragma once

#include <array>
#include <vector>

#include "engine/env/actions.h"
#include "engine/env/geometry.h"
#include "engine/env/nav_env.h"
#include "engine/nn/dqn_net.h"
#include "engine/nn/iqn_net.h"
#include "engine/rl/obs_history.h"
#include "engine/rl/risk.h"
#include "engine/rng.h"

namespace engine {

struct PilotConfig {
  int k_policy = 64;    // K
  int rtv_levels = 16;  // RTV taus i / rtv_levels, i = 1..rtv_levels/2
  RtvFormula rtv_formula = RtvFormula::kPaper;
  bool with_rtv = true;   // training turns it off: it only needs the action
  bool adaptive = false;  // ART: EWAF adapts alpha from RTV
  float alpha = 1.0f;     // the fixed CVaR alpha when not adaptive
  EwafConfig ewaf;
  float v_max_mps = 1.0f;
  // Threads a decision's products split over: training's learn threads while it acts; one where
  // the parallelism is elsewhere (evaluation workers) or a helper thread would only add waiting
  // (flights).
  int threads = 1;
};

struct Decision {
  int action = 0;
  Vec2 velocity_mps;
  float alpha = 1.0f;       // the CVaR alpha this decision used
  float rtv = 0.0f;         // RTV of the chosen action (0 for DQN or with_rtv off)
  float next_alpha = 1.0f;  // the alpha the next decision will use (ART: after the EWAF update)
  std::array<float, kNumActions> q{};  // CVaR_alpha mean per action (DQN: Q values)
  bool finite = true;            // false when any value is NaN/inf: callers must not act on it
  std::vector<float> taus;       // the RTV taus (IQN with_rtv), n = rtv_levels / 2
  std::vector<float> quantiles;  // Z(o, a; taus[i]) at [a * taus.size() + i]
};

class Pilot {
 public:
  Pilot(const IqnNet* iqn, const PilotConfig& config);
  Pilot(const DqnNet* dqn, const PilotConfig& config);

  // Start of an episode or a flight: ART returns to its risk-neutral start.
  void ResetEpisode();
  const Decision& Decide(const Observation& obs, Rng* rng);
  // Decides on a network input built by the caller (input_dim() floats), leaving the pilot's own
  // history alone: the trainer keeps its history itself, since it acts at random at times.
  const Decision& DecideOnInput(const float* input, Rng* rng);
  int input_dim() const { return static_cast<int>(state_.cols()); }

  bool is_iqn() const { return iqn_ != nullptr; }
  float alpha() const;                // the alpha of the next decision
  void set_fixed_alpha(float alpha);  // also turns ART off
  void set_adaptive(bool adaptive);
  void set_eta(float eta);
  const PilotConfig& config() const { return config_; }

 private:
  void Allocate();
  const IqnNet* iqn_ = nullptr;
  const DqnNet* dqn_ = nullptr;
  PilotConfig config_;
  EwafAdapter ewaf_;
  std::vector<float> rtv_taus_;
  ObservationHistory history_;
  bool history_started_ = false;  // false until the episode's first Decide()
  Matrix state_, taus_;
  IqnWorkspace iqn_ws_;
  DqnWorkspace dqn_ws_;
  Decision decision_;
};

}  // namespace engine
