#include "engine/env/actions.h"

#include <cassert>
#include <cmath>

namespace engine {

float ActionSpeed(int speed_index, float v_max_mps) {
  assert(speed_index >= 0 && speed_index < kNumSpeeds);
  // Exponential spacing gives fine control near obstacles and full speed in the open.
  const double e = std::exp(1.0);
  const double fraction =
      (std::exp((speed_index + 1) / static_cast<double>(kNumSpeeds)) - 1.0) / (e - 1.0);
  return static_cast<float>(fraction) * v_max_mps;
}

Vec2 ActionVelocity(int action, float v_max_mps) {
  assert(action >= 0 && action < kNumActions);
  const float speed_mps = ActionSpeed(action % kNumSpeeds, v_max_mps);
  switch (action / kNumSpeeds) {
    case 0:
      return {speed_mps, 0.0f};
    case 1:
      return {0.0f, speed_mps};
    case 2:
      return {-speed_mps, 0.0f};
    default:
      return {0.0f, -speed_mps};
  }
}

}  // namespace engine
