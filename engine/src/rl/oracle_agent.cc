#include "engine/rl/oracle_agent.h"

#include <cmath>
#include <deque>
#include <limits>

#include "engine/env/actions.h"

namespace engine {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

}  // namespace

OracleAgent::OracleAgent(const EnvConfig& config) : config_(config) {}

bool OracleAgent::Plan(const World& world) {
  world_ = &world;
  origin_m_ = -world.arena_half_width_m;
  n_ = static_cast<int>(std::ceil(2.0f * world.arena_half_width_m / kCellSize_m));
  cost_m_.assign(static_cast<size_t>(n_) * n_, kInf);
  std::vector<uint8_t> free(cost_m_.size(), 0);
  const float keep_out_m = config_.drone_radius_m + kInflation_m;
  std::deque<int> frontier;
  for (int iy = 0; iy < n_; ++iy) {
    for (int ix = 0; ix < n_; ++ix) {
      const Vec2 c{origin_m_ + (static_cast<float>(ix) + 0.5f) * kCellSize_m,
                   origin_m_ + (static_cast<float>(iy) + 0.5f) * kCellSize_m};
      const int i = CellIndex(ix, iy);
      free[i] = ClearanceAt(world, c) > keep_out_m ? 1 : 0;
      // Goal cells: a drone at the centre has arrived with room to spare.
      if (free[i] && std::hypot(c.x - world.goal.x, c.y - world.goal.y) <
                         config_.goal_radius_m - 0.5f * kCellSize_m) {
        cost_m_[i] = 0.0f;
        frontier.push_back(i);
      }
    }
  }
  // Unit costs: breadth-first search is Dijkstra here.
  while (!frontier.empty()) {
    const int i = frontier.front();
    frontier.pop_front();
    const int ix = i % n_, iy = i / n_;
    const int nx[4] = {ix + 1, ix - 1, ix, ix};
    const int ny[4] = {iy, iy, iy + 1, iy - 1};
    for (int k = 0; k < 4; ++k) {
      if (nx[k] < 0 || ny[k] < 0 || nx[k] >= n_ || ny[k] >= n_) continue;
      const int j = CellIndex(nx[k], ny[k]);
      if (!free[j] || cost_m_[j] != kInf) continue;
      cost_m_[j] = cost_m_[i] + kCellSize_m;
      frontier.push_back(j);
    }
  }
  start_cost_m_ = CostAt(world.start);
  solvable_ = std::isfinite(start_cost_m_);
  return solvable_;
}

float OracleAgent::CostAt(Vec2 p) const {
  const int cx = static_cast<int>(std::floor((p.x - origin_m_) / kCellSize_m));
  const int cy = static_cast<int>(std::floor((p.y - origin_m_) / kCellSize_m));
  float best = kInf;
  for (int iy = cy - 1; iy <= cy + 1; ++iy) {
    for (int ix = cx - 1; ix <= cx + 1; ++ix) {
      if (ix < 0 || iy < 0 || ix >= n_ || iy >= n_) continue;
      const float c = cost_m_[CellIndex(ix, iy)];
      if (c == kInf) continue;
      const float x = origin_m_ + (static_cast<float>(ix) + 0.5f) * kCellSize_m;
      const float y = origin_m_ + (static_cast<float>(iy) + 0.5f) * kCellSize_m;
      best = std::fmin(best, c + std::fabs(p.x - x) + std::fabs(p.y - y));
    }
  }
  return best;
}

int OracleAgent::Decide(Vec2 position) const {
  const float dt = config_.dt_s;
  const float clear_m = config_.drone_radius_m + kMoveMargin_m;
  int best = -1;
  float best_cost = kInf;
  int safest = 0;
  float safest_clearance = -kInf;
  for (int a = 0; a < kNumActions; ++a) {
    const Vec2 v = ActionVelocity(a, config_.v_max_mps);
    const Vec2 next{position.x + v.x * dt, position.y + v.y * dt};
    const float swept = SweptClearance(*world_, position, next);
    if (swept > safest_clearance) {
      safest_clearance = swept;
      safest = a;
    }
    if (swept <= clear_m) continue;
    // Inside the goal disc is as good as it gets; otherwise the grid's cost to go.
    const bool arrives =
        std::hypot(next.x - world_->goal.x, next.y - world_->goal.y) < config_.goal_radius_m;
    const float cost = arrives ? -1.0f : CostAt(next);
    // Strictly better only, so ties keep the first action tried.
    if (cost < best_cost) {
      best_cost = cost;
      best = a;
    }
  }
  return best >= 0 && best_cost < kInf ? best : safest;
}

}  // namespace engine
