// The action table: 4 directions (+x, +y, -x, -y) x 3 speeds exponentially spaced in (0, v_max]:
// v_i = (e^{(i+1)/3} - 1) / (e - 1) * v_max = 0.2302, 0.5516, 1.0 m/s for v_max = 1.
// Index = direction * 3 + speed. No hover action (as in the reference).
#pragma once

#include "engine/env/geometry.h"

namespace engine {

inline constexpr int kNumDirections = 4;
inline constexpr int kNumSpeeds = 3;
inline constexpr int kNumActions = kNumDirections * kNumSpeeds;

// Speed of level `speed_index` in [0, kNumSpeeds).
float ActionSpeed(int speed_index, float v_max_mps);
// World-frame velocity of action `action` in [0, kNumActions).
Vec2 ActionVelocity(int action, float v_max_mps);

}  // namespace engine
