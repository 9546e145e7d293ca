#include "flight/drone_factory.h"

namespace flight {

engine::StatusOr<std::unique_ptr<hw::Drone>> OpenDrone(const std::string& uri,
                                                       const engine::World& world,
                                                       const hw::SimDroneConfig& sim) {
  if (uri == "sim") return std::unique_ptr<hw::Drone>(new hw::SimDrone(world, sim));
  return engine::Status::FailedPrecondition("drone " + uri + ": Crazyflie links are not built yet");
}

}  // namespace flight
