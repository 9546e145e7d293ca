// Drone: the one interface a flight session talks to, whatever flies (SimDrone in real time on
// the engine's world, or a Crazyflie over CRTP). World frame: x, y in metres as in the engine's
// arena; ranges along +x, +y, -x, -y (front, left, back, right with the drone facing +x).
// Every call returns promptly (bounded by the link's timeouts); none throws.
// Thread-safety: implementations must allow EmergencyStop() and link() from any thread while
// one other thread drives the rest; everything else is called from one thread.
#pragma once

#include <array>
#include <string>

#include "engine/status.h"

namespace hw {

using engine::Status;
using engine::StatusOr;

// What the drone knows about itself at one instant.
struct DroneState {
  double time_s = 0.0;  // monotonic, seconds since Connect()
  float x_m = 0.0f, y_m = 0.0f, z_m = 0.0f;
  float vx_mps = 0.0f, vy_mps = 0.0f;
  float position_age_s = 0.0f;  // how old the position estimate is
  // Ranges +x, +y, -x, -y; NaN when the sensor has no valid reading (out of range or missing).
  std::array<float, 4> range_m{};
  std::array<float, 4> range_age_s{};  // age of each reading; +inf when never received
  bool flying = false;                 // took off and not yet landed or stopped
  bool crashed = false;  // hit something (the simulator knows; a real drone reports false)
};

struct LinkStatus {
  bool connected = false;
  float quality = 0.0f;        // 0..1: share of recent packets acknowledged
  float battery_v = -1.0f;     // < 0 when unknown
  float last_rx_age_s = 0.0f;  // seconds since the last packet from the drone
};

// What a pre-flight check needs to know.
struct PreflightInfo {
  bool multiranger_deck = false;
  bool flow_deck = false;
  float battery_v = -1.0f;  // < 0 when unknown
};

class Drone {
 public:
  virtual ~Drone() = default;
  virtual std::string Describe() const = 0;  // e.g. "sim" or "udp://127.0.0.1:19850"

  virtual Status Connect() = 0;
  virtual StatusOr<PreflightInfo> Preflight() = 0;
  // Blocks until the drone hovers at height_m (or fails).
  virtual Status TakeOff(float height_m, float duration_s) = 0;
  virtual StatusOr<DroneState> Observe() = 0;
  // World-frame horizontal velocity at the take-off height. The drone's own watchdog stops it
  // when no command arrives for a while (Crazyflie: 500 ms level-out, 2 s motors off).
  virtual Status CommandVelocity(float vx_mps, float vy_mps) = 0;
  // Controlled descent to the ground; blocks until landed or duration_s + margin has passed.
  virtual Status Land(float duration_s) = 0;
  // Motors off now. Must work from any thread, and must not block on the link for long.
  virtual void EmergencyStop() = 0;
  virtual LinkStatus link() const = 0;
  virtual void Disconnect() = 0;
};

}  // namespace hw
