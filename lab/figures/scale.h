// Plot scales: a linear map from data values to pixels, and "nice" tick steps (1, 2 or 5 times
// a power of ten) so axis labels are round numbers.
#pragma once

#include <string>
#include <vector>

namespace figures {

// Maps [domain_lo, domain_hi] linearly onto [range_lo_px, range_hi_px]. A vertical axis gives
// range_lo_px = the bottom pixel, range_hi_px = the top pixel (SVG's y grows downwards).
struct LinearScale {
  double domain_lo = 0.0, domain_hi = 1.0;
  double range_lo_px = 0.0, range_hi_px = 1.0;
  double Map(double value) const;      // extrapolates outside the domain; a zero-width domain
                                       // maps everything to range_lo_px
  double Length(double extent) const;  // |pixels| spanned by `extent` data units
};

struct Ticks {
  double lo = 0.0, hi = 1.0;  // the range the ticks were made for (NiceDomain: widened to steps)
  double step = 1.0;
  std::vector<double> values;  // multiples of step in [lo, hi], ascending
};

// The smallest nice step whose multiples inside [lo, hi] number at most max_ticks (>= 2).
// lo > hi are swapped; a zero-width range is widened around its value; non-finite input gives
// no ticks.
Ticks NiceTicks(double lo, double hi, int max_ticks);
// As NiceTicks, but [lo, hi] is first widened outwards to multiples of the step (at most
// max_ticks ticks after widening): an axis domain that starts and ends on a tick.
Ticks NiceDomain(double lo, double hi, int max_ticks);

// A tick label with as many decimals as the step needs ("0.25" for step 0.05 -> "0.25";
// "-2" for step 1); never "-0".
std::string FormatTick(double value, double step);

}  // namespace figures
