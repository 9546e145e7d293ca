#include "lab/figures/colormap.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>

namespace figures {
namespace {

// viridis sampled at t = 0, 1/8, ..., 1 (as 0xRRGGBB).
constexpr std::array<unsigned, 9> kAnchors = {0x440154, 0x472d7b, 0x3b528b, 0x2c728e, 0x21908c,
                                              0x27ad81, 0x5dc863, 0xaadc32, 0xfde725};

Rgb FromHex(unsigned hex) {
  return {((hex >> 16) & 0xff) / 255.0, ((hex >> 8) & 0xff) / 255.0, (hex & 0xff) / 255.0};
}

double Linearise(double c) { return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4); }

}  // namespace

Rgb Viridis(double t) {
  if (!(t > 0.0)) t = 0.0;  // also NaN
  t = std::min(t, 1.0);
  const double pos = t * (kAnchors.size() - 1);
  const size_t i = std::min(static_cast<size_t>(pos), kAnchors.size() - 2);
  const double f = pos - static_cast<double>(i);
  const Rgb a = FromHex(kAnchors[i]), b = FromHex(kAnchors[i + 1]);
  return {a.r + f * (b.r - a.r), a.g + f * (b.g - a.g), a.b + f * (b.b - a.b)};
}

std::string HexColor(const Rgb& c) {
  auto byte = [](double v) {
    return static_cast<unsigned>(std::lround(std::clamp(v, 0.0, 1.0) * 255.0));
  };
  char buf[8];
  std::snprintf(buf, sizeof(buf), "#%02x%02x%02x", byte(c.r), byte(c.g), byte(c.b));
  return buf;
}

double RelativeLuminance(const Rgb& c) {
  return 0.2126 * Linearise(c.r) + 0.7152 * Linearise(c.g) + 0.0722 * Linearise(c.b);
}

}  // namespace figures
