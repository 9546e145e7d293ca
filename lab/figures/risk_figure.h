// The risk figure (the paper's Fig. 4 style): RTV (left axis) and the CVaR alpha (right axis,
// 0..1) against time along one agent's trajectory, one point per decision.
#pragma once

#include <string>

#include "engine/status.h"
#include "lab/figures/axes.h"
#include "lab/figures/figure_data.h"

namespace figures {

// Layout in the figure's 640 x 400 px viewBox.
inline constexpr double kRiskWidthPx = 640.0;
inline constexpr double kRiskHeightPx = 400.0;
inline constexpr PlotBox kRiskBox = {70.0, 50.0, 480.0, 290.0};
inline constexpr double kRiskMarginFraction = 0.04;

// The time axis runs from 0 s to a round tick at or above the last decision; the RTV axis from
// 0 to a round tick at or above the largest RTV, alpha from 0 to 1. Both y domains get a 4%
// margin at each end (kRiskMarginFraction) so curves at their extremes stay off the frame. SVG
// classes: "rtv" and "alpha" (one polyline each), "title". InvalidArgument("trace.points") when the
// trace has no decision or a non-finite time.
engine::StatusOr<std::string> BuildRiskFigure(const AgentTrace& trace, const std::string& title);

}  // namespace figures
