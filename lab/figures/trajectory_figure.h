// The trajectory figure (the paper's Fig. 5 style): the arena with its walls and obstacles,
// start and goal (drawn with its goal radius), and one trajectory per agent coloured by RTV
// with a colour bar; agents differ by dash pattern and marker shape, and the legend gives each
// agent's outcome and steps. Axes in metres.
#pragma once

#include <string>

#include "engine/status.h"
#include "lab/figures/axes.h"
#include "lab/figures/figure_data.h"

namespace figures {

// Layout in the figure's 640 x 640 px viewBox: the arena square [-w, w]^2 (w = the world's
// arena half width) fills this box exactly, y pointing up.
inline constexpr double kTrajectoryWidthPx = 640.0;
inline constexpr double kTrajectoryHeightPx = 640.0;
inline constexpr PlotBox kTrajectoryBox = {60.0, 40.0, 440.0, 440.0};

// SVG classes for tests and styling: "walls", "obstacle" (polygon: closed, polyline: open),
// "goal", "start", "seg agentK" (one line per pair of consecutive trace points, K the agent's
// index), "marker agentK", "legend", "colorbar".
// InvalidArgument (field named) for a non-positive arena, a negative goal radius or non-finite
// coordinates.
engine::StatusOr<std::string> BuildTrajectoryFigure(const TrajectoryFigureInput& input);

}  // namespace figures
