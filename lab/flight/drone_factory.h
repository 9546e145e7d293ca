// Opens the drone a flight names: "sim" (a SimDrone in `world`), or a Crazyflie by URI
// ("udp://HOST:PORT" for software-in-the-loop and the emulator, "radio://..." for a Crazyradio).
#pragma once

#include <memory>
#include <string>

#include "engine/env/world.h"
#include "hw/drone.h"
#include "hw/sim_drone.h"

namespace flight {

engine::StatusOr<std::unique_ptr<hw::Drone>> OpenDrone(const std::string& uri,
                                                       const engine::World& world,
                                                       const hw::SimDroneConfig& sim);

}  // namespace flight
