#include "lab/figures/axes.h"

#include <algorithm>
#include <cmath>

namespace figures {
namespace {

constexpr double kTickLengthPx = 5.0;
constexpr double kLabelSizePx = 12.0;
constexpr double kTitleSizePx = 14.0;

bool InRange(const LinearScale& s, double px) {
  const double lo = std::min(s.range_lo_px, s.range_hi_px);
  const double hi = std::max(s.range_lo_px, s.range_hi_px);
  return px >= lo - 0.5 && px <= hi + 0.5;
}

}  // namespace

void DrawAxis(SvgDocument* doc, const PlotBox& box, AxisSide side, const LinearScale& scale,
              const Ticks& ticks, const std::string& title, const std::string& colour) {
  doc->Open("g", {{"class", "axis"}});
  TextStyle label;
  label.size_px = kLabelSizePx;
  label.fill = colour;
  TextStyle heading = label;
  heading.size_px = kTitleSizePx;
  heading.anchor = "middle";
  const ShapeStyle line = Stroked(colour, 1.0);
  if (side == AxisSide::kBottom) {
    const double y = box.bottom_px();
    doc->Line({box.left_px, y}, {box.right_px(), y}, line);
    label.anchor = "middle";
    for (double v : ticks.values) {
      const double x = scale.Map(v);
      if (!InRange(scale, x)) continue;
      doc->Line({x, y}, {x, y + kTickLengthPx}, line);
      doc->Text({x, y + kTickLengthPx + kLabelSizePx + 2.0}, FormatTick(v, ticks.step), label);
    }
    doc->Text({box.left_px + box.width_px / 2.0, y + kTickLengthPx + kLabelSizePx + 22.0}, title,
              heading);
  } else {
    const bool left = side == AxisSide::kLeft;
    const double x = left ? box.left_px : box.right_px();
    const double out = left ? -1.0 : 1.0;  // ticks point away from the box
    doc->Line({x, box.top_px}, {x, box.bottom_px()}, line);
    label.anchor = left ? "end" : "start";
    double widest_px = 0.0;
    for (double v : ticks.values) {
      const double y = scale.Map(v);
      if (!InRange(scale, y)) continue;
      const std::string text = FormatTick(v, ticks.step);
      widest_px = std::max(widest_px, 0.6 * kLabelSizePx * static_cast<double>(text.size()));
      doc->Line({x, y}, {x + out * kTickLengthPx, y}, line);
      doc->Text({x + out * (kTickLengthPx + 3.0), y + kLabelSizePx * 0.35}, text, label);
    }
    // The title clears the widest label (estimated from character count: no font metrics here).
    heading.rotate_deg = left ? -90.0 : 90.0;
    doc->Text({x + out * (kTickLengthPx + widest_px + 16.0), box.top_px + box.height_px / 2.0},
              title, heading);
  }
  doc->Close();
}

void DrawGrid(SvgDocument* doc, const PlotBox& box, const LinearScale& scale, const Ticks& ticks,
              bool vertical) {
  doc->Open("g", {{"class", "grid"}});
  const ShapeStyle grid = Stroked("#e4e4e4", 1.0);
  for (double v : ticks.values) {
    const double p = scale.Map(v);
    if (!InRange(scale, p)) continue;
    if (vertical) {
      doc->Line({p, box.top_px}, {p, box.bottom_px()}, grid);
    } else {
      doc->Line({box.left_px, p}, {box.right_px(), p}, grid);
    }
  }
  doc->Close();
}

}  // namespace figures
