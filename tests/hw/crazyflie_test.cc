// hw::Crazyflie against the CRTP emulator over a real UDP socket: a whole session (connect,
// TOCs, log blocks, pre-flight, take-off, velocity flight in the representative world, land),
// link loss and recovery, the keep-alive (a stalled caller hovers, it does not fly on), an
// emergency stop from another thread, pre-flight knobs, and a connect to nobody.
#include "hw/crazyflie.h"

#include <chrono>
#include <cmath>
#include <thread>

#include <gtest/gtest.h>

#include "engine/env/env_config.h"
#include "engine/env/scenario.h"
#include "hw/fake_crazyflie.h"
#include "hw/udp_link.h"
#include "tests/hw/hw_test_util.h"

namespace hw {
namespace {

using testing_util::NowS;
using testing_util::WaitUntil;

void SleepMs(int ms) { std::this_thread::sleep_for(std::chrono::milliseconds(ms)); }

class CrazyflieTest : public ::testing::Test {
 protected:
  void SetUp() override {
    world_ = engine::MakeRepresentativeWorld(engine::PresetPaper());
    fake_ = std::make_unique<FakeCrazyflie>(world_, FakeCrazyflieConfig{});
    ASSERT_OK(fake_->Start());
    config_.origin_x_m = world_.start.x;  // the estimate starts where the drone stands
    config_.origin_y_m = world_.start.y;
    config_.estimator_settle_ms = 50;
    config_.connection.lost_after_ms = 500;
  }
  void TearDown() override {
    if (drone_ != nullptr) drone_->Disconnect();
    fake_->Stop();
  }

  void Open() {
    StatusOr<std::unique_ptr<Drone>> d = OpenCrazyflie(fake_->uri(), config_);
    ASSERT_TRUE(d.ok()) << d.status().ToString();
    drone_ = std::move(d).value();
    cf_ = static_cast<Crazyflie*>(drone_.get());
  }
  void ConnectAndTakeOff(float height_m = 0.4f) {
    Open();
    ASSERT_OK(drone_->Connect());
    ASSERT_OK(drone_->TakeOff(height_m, 0.5f));
  }
  // Both log blocks (state estimate and ranges) have delivered recently; each streams on its own
  // period, so one arriving says nothing of the other.
  bool WaitForFreshState() {
    return WaitUntil(
               [&] {
                 const DroneState o = Observe();
                 return o.range_age_s[0] < 0.2f && o.position_age_s < 0.2f;
               },
               2.0) >= 0.0;
  }
  DroneState Observe() {
    StatusOr<DroneState> s = drone_->Observe();
    EXPECT_TRUE(s.ok()) << s.status().ToString();
    return s.ok() ? *s : DroneState{};
  }

  engine::World world_;
  std::unique_ptr<FakeCrazyflie> fake_;
  CrazyflieConfig config_;
  std::unique_ptr<Drone> drone_;
  Crazyflie* cf_ = nullptr;
};

TEST_F(CrazyflieTest, FullSessionConnectTakeOffFlyLand) {
  Open();
  EXPECT_EQ(drone_->Describe(), fake_->uri());
  const double t0 = NowS();
  ASSERT_OK(drone_->Connect());
  EXPECT_LT(NowS() - t0, 2.0);
  EXPECT_EQ(cf_->connection_status().state, ConnectionState::kReady);
  EXPECT_EQ(cf_->protocol_version(), 12);
  EXPECT_TRUE(drone_->link().connected);

  // Log blocks stream (each block on its own period): the position is the start, the ranges
  // are the world's.
  ASSERT_TRUE(WaitForFreshState());
  DroneState s = Observe();
  EXPECT_NEAR(s.x_m, world_.start.x, 1e-3f);
  EXPECT_NEAR(s.y_m, world_.start.y, 1e-3f);
  EXPECT_LT(s.position_age_s, 0.2f);
  EXPECT_FALSE(s.flying);
  EXPECT_TRUE(std::isnan(s.range_m[2]));    // -x: nothing within 4 m
  EXPECT_NEAR(s.range_m[3], 1.0f, 0.002f);  // -y: the wall at y = -4

  StatusOr<PreflightInfo> pre = drone_->Preflight();
  ASSERT_TRUE(pre.ok()) << pre.status().ToString();
  EXPECT_TRUE(pre->multiranger_deck);
  EXPECT_TRUE(pre->flow_deck);
  EXPECT_NEAR(pre->battery_v, 4.1f, 1e-4f);
  EXPECT_NEAR(drone_->link().battery_v, 4.1f, 1e-4f);

  ASSERT_OK(drone_->TakeOff(0.5f, 0.6f));
  EXPECT_EQ(fake_->state().estimator_resets, 1);  // kalman.resetEstimation before take-off
  s = Observe();
  EXPECT_TRUE(s.flying);
  EXPECT_NEAR(s.z_m, 0.5f, 0.1f);
  EXPECT_TRUE(fake_->state().flying);

  // Fly towards the goal (0, 3) on a P controller to a waypoint short of the obstacle at y = -0.2.
  const float wx = 0.0f, wy = -1.0f;
  for (int step = 0; step < 40; ++step) {  // 4 s at the 10 Hz control period
    s = Observe();
    float vx = 1.5f * (wx - s.x_m), vy = 1.5f * (wy - s.y_m);
    const float speed = std::hypot(vx, vy);
    if (speed > 0.8f) vx *= 0.8f / speed, vy *= 0.8f / speed;
    ASSERT_OK(drone_->CommandVelocity(vx, vy));
    SleepMs(100);
  }
  s = Observe();
  EXPECT_NEAR(s.x_m, wx, 0.1f);
  EXPECT_NEAR(s.y_m, wy, 0.1f);
  EXPECT_NEAR(s.z_m, 0.5f, 0.05f);
  const FakeCrazyflieState truth = fake_->state();
  EXPECT_EQ(truth.mode, FakeFlightMode::kLowLevel);
  EXPECT_NEAR(truth.x_m, s.x_m, 0.05f);  // the estimate is the emulator's truth, one log late
  EXPECT_NEAR(truth.y_m, s.y_m, 0.05f);
  // Ranges at the waypoint, along +x, +y, -x, -y, against the engine's ray cast.
  const std::array<float, 4> want = engine::CastLasers(world_, {truth.x_m, truth.y_m}, 4.0f);
  for (size_t i = 0; i < 4; ++i) EXPECT_NEAR(s.range_m[i], want[i], 0.05f) << i;
  EXPECT_NEAR(s.range_m[1], 0.8f, 0.1f);  // +y: the obstacle at y = -0.2 ahead

  ASSERT_OK(drone_->Land(0.6f));
  s = Observe();
  EXPECT_FALSE(s.flying);
  EXPECT_LT(s.z_m, 0.1f);
  ASSERT_GE(WaitUntil([&] { return !fake_->state().motors_on; }, 1.0), 0.0);
  EXPECT_NEAR(fake_->state().y_m, wy, 0.15f);  // landed where it was

  drone_->Disconnect();
  EXPECT_FALSE(drone_->link().connected);
  EXPECT_FALSE(drone_->Observe().ok());
  EXPECT_FALSE(drone_->CommandVelocity(0.1f, 0.0f).ok());
}

TEST_F(CrazyflieTest, LinkLossIsReportedWithinBoundedTimeAndRecovers) {
  Open();
  ASSERT_OK(drone_->Connect());
  ASSERT_TRUE(drone_->link().connected);
  fake_->set_drop_all(true);
  const double lost_after = WaitUntil([&] { return !drone_->link().connected; }, 2.0);
  ASSERT_GE(lost_after, 0.0) << "the link was never reported lost";
  EXPECT_GT(lost_after, 0.4);  // lost_after_ms = 500, counted from the last packet
  EXPECT_LT(lost_after, 1.0);
  const LinkStatus link = drone_->link();
  EXPECT_GT(link.last_rx_age_s, 0.5f);
  EXPECT_EQ(link.quality, 0.0f);
  EXPECT_EQ(cf_->connection_status().state, ConnectionState::kLost);
  EXPECT_EQ(cf_->connection_status().losses, 1);
  EXPECT_GT(Observe().position_age_s, 0.5f);
  EXPECT_EQ(drone_->CommandVelocity(0, 0).code(), engine::StatusCode::kFailedPrecondition);
  EXPECT_FALSE(drone_->TakeOff(0.4f, 0.5f).ok());

  // After 1 s of silence the emulator drops the log blocks, as the firmware does; back in
  // range, the connection sets them up again and data flows.
  SleepMs(700);
  fake_->set_drop_all(false);
  ASSERT_GE(WaitUntil([&] { return drone_->link().connected; }, 2.0), 0.0);
  ASSERT_TRUE(WaitForFreshState());
  EXPECT_EQ(fake_->state().log_blocks, 3);
}

TEST_F(CrazyflieTest, KeepAliveHoldsTheCommandThenHoversWhenTheCallerStalls) {
  ConnectAndTakeOff();
  ASSERT_OK(drone_->CommandVelocity(0.0f, 0.5f));
  SleepMs(300);
  EXPECT_GT(fake_->state().vy_mps, 0.3f);  // the command is being flown
  SleepMs(900);  // the caller stalls beyond command_hold_ms + the 500 ms firmware watchdog
  const FakeCrazyflieState s = fake_->state();
  EXPECT_EQ(s.mode, FakeFlightMode::kLowLevel);  // setpoints kept coming: no level-out
  EXPECT_LT(s.setpoint_age_s, 0.15);
  EXPECT_LT(std::fabs(s.vy_mps), 0.05f);  // but after command_hold_ms they say "hover here"
  EXPECT_NEAR(s.z_m, 0.4f, 0.05f);
  EXPECT_LT(s.y_m - world_.start.y, 0.5f);  // 0.4 s at 0.5 m/s plus the response
  EXPECT_TRUE(s.flying);
}

TEST_F(CrazyflieTest, EmergencyStopFromAnotherThreadStopsTheMotorsAtOnce) {
  ConnectAndTakeOff();
  ASSERT_OK(drone_->CommandVelocity(0.0f, 0.2f));
  SleepMs(200);
  ASSERT_TRUE(fake_->state().motors_on);
  double call_s = 0, stopped_s = -1;
  std::thread stopper([&] {
    const double t = NowS();
    drone_->EmergencyStop();
    call_s = NowS() - t;
  });
  stopped_s = WaitUntil([&] { return !fake_->state().motors_on; }, 1.0);
  stopper.join();
  EXPECT_LT(call_s, 0.01);  // it only queues
  ASSERT_GE(stopped_s, 0.0);
  EXPECT_LT(stopped_s, 0.1);  // one I/O step (5 ms) plus scheduling
  EXPECT_FALSE(Observe().flying);
  EXPECT_EQ(drone_->CommandVelocity(0.1f, 0.0f).code(), engine::StatusCode::kFailedPrecondition);
  SleepMs(300);
  EXPECT_FALSE(fake_->state().motors_on);  // and stays stopped (the stop keeps being resent)
}

TEST_F(CrazyflieTest, PreflightSeesMissingDecksAndLowBattery) {
  fake_->set_decks(false, false);
  fake_->set_battery_v(3.05f);
  Open();
  EXPECT_FALSE(drone_->Preflight().ok());  // not connected yet
  ASSERT_OK(drone_->Connect());
  StatusOr<PreflightInfo> pre = drone_->Preflight();
  ASSERT_TRUE(pre.ok()) << pre.status().ToString();
  EXPECT_FALSE(pre->multiranger_deck);
  EXPECT_FALSE(pre->flow_deck);
  EXPECT_NEAR(pre->battery_v, 3.05f, 1e-4f);
}

TEST_F(CrazyflieTest, RangesStopArrivingAndAge) {
  Open();
  ASSERT_OK(drone_->Connect());
  ASSERT_GE(WaitUntil([&] { return Observe().range_age_s[0] < 0.2f; }, 1.0), 0.0);
  fake_->set_stream_ranges(false);
  SleepMs(400);
  const DroneState s = Observe();
  for (float age : s.range_age_s) EXPECT_GT(age, 0.3f);
  EXPECT_LT(s.position_age_s, 0.15f);  // the state block still flows
  EXPECT_TRUE(drone_->link().connected);
}

TEST_F(CrazyflieTest, ExternalPositionArrivesInTheEstimatesFrame) {
  Open();
  EXPECT_FALSE(cf_->SendExternalPosition(0, 0, 0).ok());  // not connected
  ASSERT_OK(drone_->Connect());
  for (int i = 0; i < 3; ++i) ASSERT_OK(cf_->SendExternalPosition(0.25f, -2.5f, 0.3f));
  ASSERT_GE(WaitUntil([&] { return fake_->state().external_positions == 3; }, 1.0), 0.0);
  const FakeCrazyflieState s = fake_->state();
  EXPECT_FLOAT_EQ(s.ext_x_m, 0.25f - world_.start.x);
  EXPECT_FLOAT_EQ(s.ext_y_m, -2.5f - world_.start.y);
  EXPECT_FLOAT_EQ(s.ext_z_m, 0.3f);
  EXPECT_EQ(cf_->SendExternalPosition(NAN, 0, 0).field(), "position");
}

TEST_F(CrazyflieTest, ConnectToNobodyFailsInTime) {
  // A port nobody listens on: bind one, note it, close it.
  FakeCrazyflie probe(world_, FakeCrazyflieConfig{});
  ASSERT_OK(probe.Start());
  const std::string uri = probe.uri();
  probe.Stop();
  config_.connection.connect_timeout_ms = 300;
  StatusOr<std::unique_ptr<Drone>> d = OpenCrazyflie(uri, config_);
  ASSERT_TRUE(d.ok()) << d.status().ToString();  // UDP opens without a peer
  const double t0 = NowS();
  const Status s = (*d)->Connect();
  EXPECT_EQ(s.code(), engine::StatusCode::kIoError) << s.ToString();
  EXPECT_NE(s.message().find("no answer"), std::string::npos) << s.message();
  EXPECT_LT(NowS() - t0, 1.0);
  EXPECT_FALSE((*d)->link().connected);
  EXPECT_FALSE((*d)->TakeOff(0.4f, 1.0f).ok());
}

}  // namespace
}  // namespace hw
