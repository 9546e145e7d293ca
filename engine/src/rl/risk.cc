#include "engine/rl/risk.h"

#include <cmath>
#include <cstdio>
#include <numeric>
#include <string>

namespace engine {

void SampleCvarTaus(float alpha, int n, Rng* rng, float* taus) {
  for (int k = 0; k < n; ++k) taus[k] = alpha * rng->Uniform01f();
}

std::vector<float> RtvTaus(int n_levels) {
  std::vector<float> taus(n_levels / 2);
  for (int i = 1; i <= n_levels / 2; ++i) taus[i - 1] = static_cast<float>(i) / n_levels;
  return taus;
}

float Rtv(const float* quantiles, int n_levels, RtvFormula formula) {
  const int half = n_levels / 2;
  const float median = quantiles[half - 1];
  float sum_sq = 0.0f;
  for (int i = 0; i < half; ++i) {
    const float d = quantiles[i] - median;
    sum_sq += d * d;
  }
  const float paper = 2.0f / static_cast<float>(n_levels) * sum_sq;
  return formula == RtvFormula::kPaper ? paper : paper / 4.0f;
}

EwafAdapter::EwafAdapter(const EwafConfig& config) : config_(config) { Reset(); }

void EwafAdapter::Reset() {
  w1_ = config_.w1_init;
  w2_ = config_.w2_init;
  has_previous_ = false;
  previous_ = 0.0f;
  recent_rtv_.clear();
  recent_feedback_.clear();
}

float EwafAdapter::AlphaFromLogits(float w1, float w2, float b) {
  // Shift by the larger logit so exp never overflows; the ratio is unchanged.
  const float m = std::max(w1, w2);
  const float e1 = std::exp(w1 - m);
  const float e2 = std::exp(w2 - m);
  return ((b + 1.0f) * e1 + e2) / ((b + 1.0f) * (e1 + e2));
}

namespace {

std::string OpenRange(double hi) {
  char buf[48];
  std::snprintf(buf, sizeof(buf), "must be in (0, %g]", hi);
  return buf;
}

}  // namespace

Status EwafConfig::Validate() const {
  if (!(eta > 0.0f && eta <= kEwafEtaMax))
    return Status::InvalidArgument("eta", OpenRange(kEwafEtaMax));
  if (!(b > 0.0f && b <= kEwafBMax)) return Status::InvalidArgument("b", OpenRange(kEwafBMax));
  if (window < 1 || window > kEwafWindowMax)
    return Status::InvalidArgument("window",
                                   "must be in [1, " + std::to_string(kEwafWindowMax) + "]");
  if (!std::isfinite(w1_init)) return Status::InvalidArgument("w1_init", "must be finite");
  if (!std::isfinite(w2_init)) return Status::InvalidArgument("w2_init", "must be finite");
  return Status::Ok();
}

void SelectEwafVariant(EwafConfig* config, EwafVariant variant) {
  if (config->variant != variant) config->eta = variant == EwafVariant::kPaper ? 0.5f : 2.0f;
  config->variant = variant;
}

const char* EwafVariantName(EwafVariant variant) {
  return variant == EwafVariant::kPaper ? "paper" : "reference";
}

float EwafAdapter::alpha() const { return AlphaFromLogits(w1_, w2_, config_.b); }

float EwafAdapter::Update(float rtv) {
  if (!std::isfinite(rtv)) return alpha();  // a bad estimate must not poison the logits
  if (config_.variant == EwafVariant::kPaper) {
    if (has_previous_) {
      const float f = rtv - previous_;
      w1_ -= config_.eta * f;
      w2_ += config_.eta * f;
    }
    previous_ = rtv;
    has_previous_ = true;
    return alpha();
  }
  // Reference: feedback is the drop of the windowed RTV sum (positive = getting safer), averaged
  // over the last `window` feedbacks, and moves the alpha logit up.
  recent_rtv_.push_back(rtv);
  if (static_cast<int>(recent_rtv_.size()) > config_.window) recent_rtv_.pop_front();
  const float sum = std::accumulate(recent_rtv_.begin(), recent_rtv_.end(), 0.0f);
  if (has_previous_) {
    recent_feedback_.push_back(previous_ - sum);
    if (static_cast<int>(recent_feedback_.size()) > config_.window) recent_feedback_.pop_front();
    const float mean_fb = std::accumulate(recent_feedback_.begin(), recent_feedback_.end(), 0.0f) /
                          static_cast<float>(recent_feedback_.size());
    w1_ += config_.eta * mean_fb;
    w2_ -= config_.eta * mean_fb;
  }
  previous_ = sum;
  has_previous_ = true;
  return alpha();
}

}  // namespace engine
