// Axes for the figures: an axis line along one side of a plot box with outward ticks, tick
// labels and a title, and light grid lines across the box.
#pragma once

#include <string>

#include "lab/figures/scale.h"
#include "lab/figures/svg_writer.h"

namespace figures {

// The plot box in pixels.
struct PlotBox {
  double left_px = 0.0, top_px = 0.0, width_px = 1.0, height_px = 1.0;
  double right_px() const { return left_px + width_px; }
  double bottom_px() const { return top_px + height_px; }
};

enum class AxisSide { kBottom, kLeft, kRight };

// `scale` maps data to pixels along the axis (x for kBottom, y otherwise); ticks outside the
// scale's pixel range are skipped. `colour` colours the line, labels and title (it ties a
// y axis to its curve).
void DrawAxis(SvgDocument* doc, const PlotBox& box, AxisSide side, const LinearScale& scale,
              const Ticks& ticks, const std::string& title, const std::string& colour = "#222222");

// Grid lines at the ticks: vertical ones for an x scale (vertical = true), horizontal otherwise.
void DrawGrid(SvgDocument* doc, const PlotBox& box, const LinearScale& scale, const Ticks& ticks,
              bool vertical);

}  // namespace figures
