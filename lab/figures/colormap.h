// A viridis-like colour map for values in [0, 1]: dark blue-violet through teal to yellow, with
// luminance rising monotonically so the order of values reads in greyscale and for colour-blind
// readers. Built by linear interpolation between nine anchor colours.
#pragma once

#include <string>

namespace figures {

struct Rgb {
  double r = 0.0, g = 0.0, b = 0.0;  // sRGB components in [0, 1]
};

// t is clamped to [0, 1]; NaN maps to 0.
Rgb Viridis(double t);
// "#rrggbb".
std::string HexColor(const Rgb& c);
// WCAG relative luminance (linearised sRGB, Rec. 709 weights), in [0, 1].
double RelativeLuminance(const Rgb& c);

}  // namespace figures
