// The plain inputs of the figures: an episode's world and, per agent, its trace in metres and
// seconds. Filled by `artiqn figure` from evaluator traces, or by hand in tests.
#pragma once

#include <string>
#include <vector>

#include "engine/env/world.h"

namespace figures {

struct TracePoint {
  double t_s = 0.0;
  double x_m = 0.0, y_m = 0.0;
  double rtv = 0.0;     // RTV of the decision taken here (drives the colour of the next segment)
  double alpha = 1.0;   // CVaR alpha of that decision
  bool decided = true;  // false for the final position, where no decision was taken
};

struct AgentTrace {
  std::string name;     // legend label, e.g. "IQN(0.1)"
  std::string outcome;  // "reached", "collision" or "timeout"
  int steps = 0;
  std::vector<TracePoint> points;  // in time order; consecutive points make one segment
};

struct TrajectoryFigureInput {
  engine::World world;  // arena, obstacles, start and goal; the segment table is not used
  double goal_radius_m = 0.1;
  std::vector<AgentTrace> agents;
  std::string title;
  double marker_every_s = 1.0;  // agent markers along each trajectory, so speed reads off spacing
};

}  // namespace figures
