// Risk measures of ART-IQN: CVaR-distorted tau sampling, the right-truncated variance (RTV) of
// a return distribution, and the EWAF risk adapter that turns RTV feedback into a CVaR alpha.
#pragma once

#include <deque>
#include <vector>

#include "engine/rng.h"
#include "engine/status.h"

namespace engine {

// CVaR_alpha distortion: tau ~ U[0, alpha] (paper III-B.2). Fills `taus` with n samples.
void SampleCvarTaus(float alpha, int n, Rng* rng, float* taus);

// The RTV quantile levels tau_i = i / N for i = 1..N/2 (tau_{N/2} = 0.5 is the median).
// REQUIRES: n_levels >= 2 and even.
std::vector<float> RtvTaus(int n_levels);

enum class RtvFormula {
  kPaper = 0,      // 2/N sum_{i=1}^{N/2} (F^-1(i/N) - F^-1(1/2))^2
  kReference = 1,  // the reference's "tcv": the same sum / (N/2) / 4, i.e. the paper's value / 4
};

// `quantiles` holds F^-1(tau_i) at RtvTaus(n_levels) (so n_levels / 2 values, median last).
float Rtv(const float* quantiles, int n_levels, RtvFormula formula);

enum class EwafVariant {
  kPaper = 0,      // Algorithm 1: f = RTV_t - RTV_{t-1}; w1 -= eta f; w2 += eta f
  kReference = 1,  // the reference's windowed forecaster (sum of last 5 RTVs, mean of 5 feedbacks)
};

// EWAF's limits: eta = 0 would freeze alpha; b <= 0 leaves alpha's range (1/(b+1), 1) empty of
// risk aversion. Every reader of an eta or b (CLI flags, job configs, tuned model headers) checks
// these.
inline constexpr float kEwafEtaMax = 100.0f;  // eta in (0, kEwafEtaMax]
inline constexpr float kEwafBMax = 1000.0f;   // b in (0, kEwafBMax]
inline constexpr int kEwafWindowMax = 1000;

struct EwafConfig {
  EwafVariant variant = EwafVariant::kPaper;
  float eta = 0.5f;      // step size (paper Table I); the reference uses 2
  float b = 9.0f;        // alpha in (1/(b+1), 1)
  int window = 5;        // kReference only
  float w1_init = 3.0f;  // starts risk-neutral: alpha ~ 0.998
  float w2_init = -3.0f;
  Status Validate() const;  // InvalidArgument naming "eta", "b", "window" or "w1_init"/"w2_init"
};

// Switches `config` to `variant`; a switch also takes that variant's own step size (the paper's
// eta = 0.5, the reference's 2), since the two step sizes act on different feedback scales.
void SelectEwafVariant(EwafConfig* config, EwafVariant variant);
const char* EwafVariantName(EwafVariant variant);  // "paper" | "reference"

// Exponentially weighted average forecasting of the CVaR alpha from RTV feedback.
// alpha = ((b+1) e^{w1} + e^{w2}) / ((b+1)(e^{w1} + e^{w2})).
class EwafAdapter {
 public:
  explicit EwafAdapter(const EwafConfig& config = {});
  void Reset();
  // Feeds the RTV of the current step; returns the alpha to use for the next decision.
  // The first call only records RTV (no previous value to difference against).
  float Update(float rtv);
  float alpha() const;
  float w1() const { return w1_; }
  float w2() const { return w2_; }
  const EwafConfig& config() const { return config_; }
  void set_eta(float eta) { config_.eta = eta; }

  // alpha for given logits (exposed for tests).
  static float AlphaFromLogits(float w1, float w2, float b);

 private:
  EwafConfig config_;
  float w1_ = 0.0f, w2_ = 0.0f;
  bool has_previous_ = false;
  float previous_ = 0.0f;              // previous RTV (paper) or previous window sum (reference)
  std::deque<float> recent_rtv_;       // reference: last `window` RTVs
  std::deque<float> recent_feedback_;  // reference: last `window` feedbacks
};

}  // namespace engine
