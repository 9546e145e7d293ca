// The arena as an RGB image for render_mode="rgb_array": walls and obstacles (every segment of
// the world), the goal disc, the start, the drone and its four laser beams, y up.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "engine/env/world.h"

namespace artiqn_py {

// size_px x size_px x 3 bytes, row-major from the top row.
std::vector<uint8_t> RenderArena(const engine::World& world, engine::Vec2 drone,
                                 const std::array<float, 4>& lasers_m, float goal_radius_m,
                                 int size_px);

}  // namespace artiqn_py
