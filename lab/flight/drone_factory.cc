#include "lab/flight/drone_factory.h"

#include "hw/crazyflie.h"

namespace flight {

engine::StatusOr<std::unique_ptr<hw::Drone>> OpenDrone(const std::string& uri,
                                                       const engine::World& world,
                                                       const hw::SimDroneConfig& sim) {
  if (uri == "sim") {
    ENGINE_RETURN_IF_ERROR(hw::ValidateSimDroneConfig(sim));
    return std::unique_ptr<hw::Drone>(new hw::SimDrone(world, sim));
  }
  // The flow deck's estimate starts at (0, 0) where the drone stands: that spot is the
  // scenario's start in the world frame.
  hw::CrazyflieConfig config;
  config.origin_x_m = world.start.x;
  config.origin_y_m = world.start.y;
  return hw::OpenCrazyflie(uri, config);
}

}  // namespace flight
