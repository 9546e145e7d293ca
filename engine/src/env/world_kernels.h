// Kernels private to engine_env: fused variants of the public World kernels for NavEnv::Step.
#pragma once

#include "engine/env/world.h"

namespace engine {

struct MoveClearance {
  float swept_m;  // SweptClearance(world, p0, p1)
  float end_m;    // ClearanceAt(world, p1)
};

// One pass over the segment table for both numbers a swept-collision step needs: the distance
// from p1 to each segment is one of the four terms of the swept distance anyway.
MoveClearance SweptAndEndClearance(const World& world, Vec2 p0, Vec2 p1);

}  // namespace engine
