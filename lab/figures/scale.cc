#include "lab/figures/scale.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace figures {
namespace {

// Tick indices k with k * step in [lo, hi] (a small tolerance keeps 0.3 / 0.1 = 2.9999... in).
long FirstIndex(double lo, double step) { return std::lround(std::ceil(lo / step - 1e-9)); }
long LastIndex(double hi, double step) { return std::lround(std::floor(hi / step + 1e-9)); }

Ticks Make(double lo, double hi, int max_ticks, bool widen) {
  Ticks t;
  if (!std::isfinite(lo) || !std::isfinite(hi)) return t;
  if (lo > hi) std::swap(lo, hi);
  if (hi - lo < 1e-12) {  // one value: give it a unit-sized neighbourhood on its own scale
    const double pad = 0.5 * std::max(1.0, std::fabs(lo));
    lo -= pad;
    hi += pad;
  }
  max_ticks = std::max(2, max_ticks);
  // Start a decade below the raw step so the search sees every candidate that could fit.
  const double raw = (hi - lo) / max_ticks;
  double decade = std::pow(10.0, std::floor(std::log10(raw)) - 1.0);
  for (int guard = 0; guard < 40; ++guard, decade *= 10.0) {
    for (double mult : {1.0, 2.0, 5.0}) {
      const double step = mult * decade;
      long first = FirstIndex(lo, step), last = LastIndex(hi, step);
      if (widen) {
        first = std::lround(std::floor(lo / step + 1e-9));
        last = std::lround(std::ceil(hi / step - 1e-9));
      }
      if (last - first + 1 > max_ticks) continue;
      t.step = step;
      t.lo = widen ? static_cast<double>(first) * step : lo;
      t.hi = widen ? static_cast<double>(last) * step : hi;
      for (long k = first; k <= last; ++k) t.values.push_back(static_cast<double>(k) * step);
      return t;
    }
  }
  return t;
}

}  // namespace

double LinearScale::Map(double value) const {
  const double width = domain_hi - domain_lo;
  if (width == 0.0) return range_lo_px;
  return range_lo_px + (value - domain_lo) / width * (range_hi_px - range_lo_px);
}

double LinearScale::Length(double extent) const {
  const double width = domain_hi - domain_lo;
  if (width == 0.0) return 0.0;
  return std::fabs(extent / width * (range_hi_px - range_lo_px));
}

Ticks NiceTicks(double lo, double hi, int max_ticks) { return Make(lo, hi, max_ticks, false); }
Ticks NiceDomain(double lo, double hi, int max_ticks) { return Make(lo, hi, max_ticks, true); }

std::string FormatTick(double value, double step) {
  int decimals = 0;
  if (step > 0.0 && std::isfinite(step))
    decimals = std::max(0, static_cast<int>(-std::floor(std::log10(step) + 1e-9)));
  // Steps are 1, 2 or 5 times a power of ten, so the step's decade gives enough decimals.
  // Snapping near-zero values avoids "-0.0" from accumulated rounding.
  if (std::fabs(value) < 0.5 * step) value = 0.0;
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, value);
  return buf;
}

}  // namespace figures
