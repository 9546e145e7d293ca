// The drone factory refuses a simulated drone whose knobs are out of their limits, naming the
// knob as the flight config spells it, before anything flies.
#include "lab/flight/drone_factory.h"

#include <gtest/gtest.h>

#include "engine/env/env_config.h"
#include "engine/env/scenario.h"

namespace flight {
namespace {

TEST(DroneFactory, ASimulatedDroneOutsideItsLimitsIsRefusedByName) {
  const engine::World world = engine::MakeRepresentativeWorld(engine::PresetPaper());
  hw::SimDroneConfig sim;
  EXPECT_TRUE(OpenDrone("sim", world, sim).ok());
  sim.command_latency_s = hw::kSimMaxLatency_s * 2;
  engine::StatusOr<std::unique_ptr<hw::Drone>> drone = OpenDrone("sim", world, sim);
  ASSERT_FALSE(drone.ok());
  EXPECT_EQ(drone.status().field(), "latency_s");
  sim = hw::SimDroneConfig{};
  sim.time_scale = hw::kSimMaxTimeScale + 1;
  EXPECT_EQ(OpenDrone("sim", world, sim).status().field(), "time_scale");
}

}  // namespace
}  // namespace flight
