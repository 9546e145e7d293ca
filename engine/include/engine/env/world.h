// World: the static part of one episode (arena walls, obstacles, start, goal) plus the
// structure-of-arrays segment table the hot kernels run on. Walls count as obstacles for lasers
// and collisions, as in the reference. A World is immutable during an episode; NavEnv owns one.
#pragma once

#include <array>
#include <vector>

#include "engine/env/geometry.h"

namespace engine {

struct World {
  float arena_half_width_m = 4.0f;  // walls at x, y = +-half width
  std::vector<Obstacle> obstacles;  // without the walls
  Vec2 start;
  Vec2 goal;

  // Segment table, walls first, padded to a multiple of 16 with far-away degenerate segments so
  // the kernels need no remainder loop. Rebuilt by BuildSegments().
  std::vector<float> ax, ay, bx, by;
  int n_segments = 0;  // real segments (without padding)

  // Rebuilds the segment table from the walls and `obstacles`. Call after editing them.
  void BuildSegments();
};

// Ranges of the 4 lasers along +x, +y, -x, -y from `p`, exact (no noise), each clipped to
// `range_m` (a beam that hits nothing reads range_m).
std::array<float, 4> CastLasers(const World& world, Vec2 p, float range_m);

// Smallest distance from `p` to any segment (walls included).
float ClearanceAt(const World& world, Vec2 p);

// Smallest distance from the straight path p0 -> p1 to any segment: the drone disc of radius r
// collides on that move iff this is <= r (touching counts, as in the reference). It is exact for
// the whole path, so a fast drone cannot tunnel through a thin wall between two steps.
float SweptClearance(const World& world, Vec2 p0, Vec2 p1);

}  // namespace engine
