// A whole flight session over CRTP: FlightSession -> hw::Crazyflie -> UDP -> the firmware
// emulator, with a scripted pilot flying around the representative world's obstacles to the goal.
// Then the session lands on the goal, as it would with a real Crazyflie in a room.
#include <cmath>

#include <gtest/gtest.h>

#include "engine/env/env_config.h"
#include "engine/env/scenario.h"
#include "hw/crazyflie.h"
#include "hw/fake_crazyflie.h"
#include "lab/flight/flight_session.h"
#include "tests/hw/hw_test_util.h"

namespace flight {
namespace {

class States : public FlightObserver {
 public:
  void OnState(FlightState state, const std::string&) override { states.push_back(state); }
  void OnFrame(const FlightFrame& frame) override { frames.push_back(frame); }
  std::vector<FlightState> states;
  std::vector<FlightFrame> frames;
};

TEST(CrazyflieSessionTest, FliesAScenarioToTheGoalOverCrtpAndLands) {
  // The U-shape's cup sits between start and goal; a pilot that goes round it by waypoints
  // (left of the cup, then up, then to the goal) needs the ranges and the estimate to be right.
  const engine::World world = engine::MakeUShapeWorld(engine::PresetPaper());
  hw::FakeCrazyflie emulator(world, hw::FakeCrazyflieConfig{});
  ASSERT_TRUE(emulator.Start().ok());
  hw::CrazyflieConfig cf;
  cf.origin_x_m = world.start.x;
  cf.origin_y_m = world.start.y;
  cf.estimator_settle_ms = 50;
  engine::StatusOr<std::unique_ptr<hw::Drone>> drone = hw::OpenCrazyflie(emulator.uri(), cf);
  ASSERT_TRUE(drone.ok()) << drone.status().ToString();

  const std::vector<engine::Vec2> waypoints = {
      {-1.7f, world.start.y}, {-1.7f, world.goal.y}, world.goal};
  size_t next = 0;
  engine::Decision decision;
  int min_range_steps = 0;
  Policy policy = [&](const engine::Observation& obs) -> const engine::Decision& {
    const engine::Vec2 target = waypoints[next];
    float dx = target.x - obs[0], dy = target.y - obs[1];
    if (std::hypot(dx, dy) < 0.15f && next + 1 < waypoints.size()) ++next;
    const float n = std::max(1e-3f, std::hypot(dx, dy));
    const float speed = std::min(1.0f, 1.5f * n);  // slow down near each waypoint
    decision = engine::Decision();
    decision.velocity_mps = {speed * dx / n, speed * dy / n};
    for (int i = 3; i < 7; ++i) min_range_steps += obs[i] < 0.2f ? 1 : 0;
    return decision;
  };
  FlightConfig config;
  config.height_m = 0.4f;
  config.takeoff_s = 1.0f;
  config.land_s = 1.0f;
  config.goal_radius_m = 0.15f;
  config.limits.max_steps = 400;
  States states;
  FlightSession session(drone->get(), policy, nullptr, world, config, &states);
  const FlightResult r = session.Run();
  drone.value()->Disconnect();

  EXPECT_EQ(r.outcome, FlightOutcome::kReached) << r.reason;
  EXPECT_EQ(r.final_state, FlightState::kLanded);
  EXPECT_EQ(min_range_steps, 0);  // never closer than 0.2 m to anything
  // The last packets (high-level stop, then the disconnect's stop) are on their way over UDP
  // when Run() returns; on a loaded machine the emulator's thread may not have read them yet.
  EXPECT_GE(hw::testing_util::WaitUntil([&] { return !emulator.state().motors_on; }, 1.0), 0.0)
      << "motors still on 1 s after the session ended";
  const hw::FakeCrazyflieState s = emulator.state();
  EXPECT_LT(std::hypot(s.x_m - world.goal.x, s.y_m - world.goal.y), 0.4f)
      << "landed at " << s.x_m << ", " << s.y_m;
  ASSERT_GT(states.frames.size(), 40u);
  // The frames carry the real ranges: somewhere along the way the cup's wall was seen at the
  // side (+x beam, along the x = -1.2 wall between the cup and the drone).
  float closest_plus_x = 4.0f;
  for (const FlightFrame& f : states.frames)
    closest_plus_x = std::min(closest_plus_x, f.lasers_m[0]);
  EXPECT_LT(closest_plus_x, 1.0f);
  emulator.Stop();
}

}  // namespace
}  // namespace flight
