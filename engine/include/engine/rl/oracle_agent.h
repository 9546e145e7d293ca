// OracleAgent: a reference agent that does not learn and knows the map. It computes the
// shortest collision-free path to the goal disc on a grid over the arena (the drone's radius
// inflated by a safety margin; 4-connected, because every action moves along an axis, so the
// grid distance is the L1 path length the action table can fly) and flies it greedily with the
// action table: each step takes the action whose landing point is closest to the goal along the
// grid, among the moves whose swept path stays clear. It tells how many maps are solvable at all
// and what the best navigation time is: the ceiling of Table II.
#pragma once

#include <vector>

#include "engine/env/env_config.h"
#include "engine/env/world.h"

namespace engine {

class OracleAgent {
 public:
  explicit OracleAgent(const EnvConfig& config);

  // Plans from every cell to the goal of `world`. Returns whether the start can reach it.
  bool Plan(const World& world);
  bool solvable() const { return solvable_; }
  // Grid path length from the start to the goal disc (L1, metres); infinite when unsolvable.
  float path_length_m() const { return start_cost_m_; }
  // The action to take at `position` (the world of the last Plan). When no move stays clear,
  // the slowest move that keeps the most clearance.
  int Decide(Vec2 position) const;

  static constexpr float kCellSize_m = 0.05f;
  // Cells whose centre is closer than drone radius + this to a segment are blocked.
  static constexpr float kInflation_m = 0.06f;
  // A move is taken only if its swept path keeps drone radius + this from every segment.
  static constexpr float kMoveMargin_m = 0.02f;

 private:
  // Cost to go from `p`: over the 3 x 3 cells around p, min of cell cost + L1 distance to it.
  float CostAt(Vec2 p) const;
  int CellIndex(int ix, int iy) const { return iy * n_ + ix; }

  EnvConfig config_;
  const World* world_ = nullptr;
  int n_ = 0;                  // cells per side
  float origin_m_ = 0.0f;      // x = y of the first cell's lower-left corner
  std::vector<float> cost_m_;  // per cell; +inf blocked or unreachable
  bool solvable_ = false;
  float start_cost_m_ = 0.0f;
};

}  // namespace engine
