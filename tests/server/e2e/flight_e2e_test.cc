// Flights end to end: a real server, a real `run-job` flight child flying a SimDrone, the HTTP
// command route, the WebSocket frames, and the safety of a flight whose controlling client or
// server goes away.
#include <chrono>
#include <string>

#include <gtest/gtest.h>

#include "engine/env/scenario.h"
#include "hw/fake_crazyflie.h"
#include "tests/server/e2e/e2e_util.h"
#include "tests/server/e2e/server_process.h"
#include "tests/server/ws/ws_test_client.h"
#include "tests/testutil/read_file.h"
#include "tests/testutil/wait_until.h"

namespace e2e {
namespace {

using testutil::ReadFile;

// A 20 x 20 m arena with one box: an untrained pilot cannot reach a wall or the goal (6 m away)
// in the few metres these flights last, so each ends the way the test means it to.
const char* kWideMap = R"({"arena_half_width_m": 10, "start": [0, -3], "goal": [0, 3],
  "obstacles": [{"type": "rect", "center": [6, 6], "size": [1, 1]}]})";

class FlightTest : public ::testing::Test {
 protected:
  void SetUp() override {
    server_ = std::make_unique<ServerProcess>(MakeTempDir("artiqn_flight"));
    ASSERT_TRUE(server_->Start()) << "server did not start; see " << server_->data_dir();
    client_ = server_->Client();
    // A tiny trained model: the flight needs a valid one, not a good one.
    Reply train = Call(*client_, "POST", "/api/v1/jobs", TrainBody("pilot", 300));
    ASSERT_EQ(train.status, 201) << train.text;
    ASSERT_EQ(WaitJob(*client_, train.body["id"])["status"], "succeeded");
    model_run_ = train.body["run_id"];
  }

  Reply LaunchFlight(const std::string& extra_config) {
    return Call(*client_, "POST", "/api/v1/jobs",
                R"({"kind": "flight", "name": "fly", "config": {"model": )" +
                    std::to_string(model_run_) + R"(, "drone": "sim", "scenario": "map", "map": )" +
                    kWideMap + extra_config + "}}");
  }

  // Reads the run's WebSocket until a flight_state `state` (true) or the time runs out.
  bool WaitForState(server::wstest::TestWsClient* ws, const std::string& state) {
    while (std::optional<json> m = ws->ReadJson(std::chrono::milliseconds(10000))) {
      if ((*m)["type"] == "flight_state" && (*m)["data"]["state"] == state) return true;
    }
    return false;
  }

  // Reads the run's WebSocket until `n` more frames have come (true) or none comes for 10 s.
  bool WaitForFrames(server::wstest::TestWsClient* ws, int n) {
    while (n > 0) {
      const std::optional<json> m = ws->ReadJson(std::chrono::milliseconds(10000));
      if (!m) return false;
      if ((*m)["type"] == "frame") --n;
    }
    return true;
  }

  std::unique_ptr<ServerProcess> server_;
  std::unique_ptr<httplib::Client> client_;
  int64_t model_run_ = 0;
};

TEST_F(FlightTest, AFlightStreamsFramesStoresItsTrajectoryAndEndsWithAnOutcome) {
  Reply created = LaunchFlight(R"(, "time_scale": 4, "max_steps": 30)");
  ASSERT_EQ(created.status, 201) << created.text;
  const int64_t job = created.body["id"], run = created.body["run_id"];
  server::wstest::TestWsClient live(server_->ws_port());
  ASSERT_TRUE(live.Connect("/ws?topics=run:" + std::to_string(run) + "&since=0").ok);
  const json done = WaitJob(*client_, job, 60);
  ASSERT_EQ(done["status"], "succeeded") << done.dump();

  int frames = 0;
  bool saw_world = false;
  std::vector<std::string> states;
  json last_frame;
  while (std::optional<json> m = live.ReadJson(std::chrono::milliseconds(3000))) {
    const std::string type = (*m)["type"];
    if (type == "world") saw_world = (*m)["data"]["obstacles"].size() == 1;
    if (type == "flight_state") states.push_back((*m)["data"]["state"]);
    if (type == "frame") {
      ++frames;
      last_frame = (*m)["data"];
    }
    if (type == "done") break;
  }
  EXPECT_TRUE(saw_world);
  EXPECT_EQ(frames, 30);
  for (const char* key : {"t", "x", "y", "vx", "vy", "lasers", "action", "alpha", "rtv",
                          "quantiles", "taus", "q", "link", "cmd_vx", "cmd_vy"})
    EXPECT_TRUE(last_frame.contains(key)) << key;
  EXPECT_EQ(last_frame["lasers"].size(), 4u);
  EXPECT_EQ(last_frame["quantiles"].size(), 12u * last_frame["taus"].size());
  ASSERT_GE(states.size(), 5u);
  EXPECT_EQ(states.front(), "connecting");
  EXPECT_EQ(states.back(), "landed");

  Reply r = Call(*client_, "GET", "/api/v1/runs/" + std::to_string(run));
  EXPECT_EQ(r.body["status"], "succeeded");
  EXPECT_EQ(r.body["outcome"], "timeout");
  Reply traj =
      Call(*client_, "GET", "/api/v1/runs/" + std::to_string(run) + "/trajectory?episode=1");
  ASSERT_EQ(traj.status, 200) << traj.text;
  EXPECT_EQ(traj.body["steps"].size(), 30u);
  EXPECT_TRUE(traj.body["world"]["obstacles"].is_array());
  // A finished flight takes no more commands.
  Reply late = Call(*client_, "POST", "/api/v1/jobs/" + std::to_string(job) + "/command",
                    R"({"op": "land"})");
  EXPECT_EQ(late.status, 409) << late.text;
}

TEST_F(FlightTest, ACollisionFailsTheRunInAPilotsWordsNotAsAnInternalError) {
  // The start sits in a 0.6 m cell: every action (there is no hover) meets a wall within a few
  // steps, so the flight ends in a collision whatever the untrained pilot picks.
  const char* boxed = R"({"arena_half_width_m": 4, "start": [0, -3], "goal": [0, 3], "obstacles": [
    {"type": "polyline", "closed": true, "points": [[-0.3, -3.3], [0.3, -3.3], [0.3, -2.7], [-0.3, -2.7]]}]})";
  Reply created = Call(
      *client_, "POST", "/api/v1/jobs",
      R"({"kind": "flight", "name": "boxed", "config": {"model": )" + std::to_string(model_run_) +
          R"(, "drone": "sim", "scenario": "map", "time_scale": 4, "map": )" + boxed + "}}");
  ASSERT_EQ(created.status, 201) << created.text;
  const json done = WaitJob(*client_, created.body["id"], 60);
  EXPECT_EQ(done["status"], "failed") << done.dump();
  Reply run = Call(*client_, "GET", "/api/v1/runs/" + created.body["run_id"].dump());
  EXPECT_EQ(run.body["outcome"], "collision");
  const std::string error = run.body["error"];
  EXPECT_EQ(error.rfind("the flight ended in a collision: ", 0), 0u) << error;
  for (const char* internal : {"exit code", "run-job", "internal"})
    EXPECT_EQ(error.find(internal), std::string::npos) << internal << " in: " << error;
}

TEST_F(FlightTest, LandCommandEndsTheFlightLandedAndBadCommandsAreRefused) {
  Reply created = LaunchFlight(R"(, "max_steps": 100000)");
  ASSERT_EQ(created.status, 201) << created.text;
  const int64_t job = created.body["id"], run = created.body["run_id"];
  server::wstest::TestWsClient live(server_->ws_port());
  ASSERT_TRUE(live.Connect("/ws?topics=run:" + std::to_string(run) + "&since=0").ok);
  ASSERT_TRUE(WaitForState(&live, "flying"));
  const std::string cmd = "/api/v1/jobs/" + std::to_string(job) + "/command";
  EXPECT_EQ(Call(*client_, "POST", cmd, R"({"op": "set_alpha", "value": 2})").status, 400);
  EXPECT_EQ(Call(*client_, "POST", cmd, R"({"op": "set_alpha"})").body["error"]["field"], "value");
  EXPECT_EQ(Call(*client_, "POST", cmd, R"({"op": "warp"})").body["error"]["field"], "op");
  EXPECT_EQ(Call(*client_, "POST", cmd, R"({"op": "set_alpha", "value": 0.3})").status, 202);
  // The next frames fly at the alpha set.
  bool alpha_set = false;
  while (std::optional<json> m = live.ReadJson(std::chrono::milliseconds(3000))) {
    if ((*m)["type"] == "frame" && std::abs((*m)["data"]["alpha"].get<double>() - 0.3) < 1e-6) {
      alpha_set = true;
      break;
    }
  }
  EXPECT_TRUE(alpha_set);
  EXPECT_EQ(Call(*client_, "POST", cmd, R"({"op": "land"})").status, 202);
  const json done = WaitJob(*client_, job, 30);
  EXPECT_EQ(done["status"], "succeeded") << done.dump();
  EXPECT_EQ(Call(*client_, "GET", "/api/v1/runs/" + std::to_string(run)).body["outcome"], "landed");
}

TEST_F(FlightTest, AControllingClientThatGoesQuietMakesTheDroneLand) {
  // The dashboard holds a lease with keepalives; when they stop (tab closed, network gone) the
  // flight lands on its own.
  Reply created = LaunchFlight(R"(, "max_steps": 100000, "lease_s": 0.5)");
  ASSERT_EQ(created.status, 201) << created.text;
  const int64_t job = created.body["id"], run = created.body["run_id"];
  const std::string cmd = "/api/v1/jobs/" + std::to_string(job) + "/command";
  server::wstest::TestWsClient live(server_->ws_port());
  ASSERT_TRUE(live.Connect("/ws?topics=run:" + std::to_string(run) + "&since=0").ok);
  ASSERT_TRUE(WaitForState(&live, "flying"));
  // Eight keepalives two frames (0.2 s of flight) apart: 1.6 s, three leases, still flying.
  // Paced by the flight's own frames, so a slow machine slows the client with the flight.
  for (int i = 0; i < 8; ++i) {
    EXPECT_EQ(Call(*client_, "POST", cmd, R"({"op": "keepalive"})").status, 202);
    ASSERT_TRUE(WaitForFrames(&live, 2));
  }
  EXPECT_EQ(Call(*client_, "GET", "/api/v1/jobs/" + std::to_string(job)).body["status"], "running");
  const json done = WaitJob(*client_, job, 30);  // the client goes quiet
  EXPECT_EQ(done["status"], "failed");
  EXPECT_NE(done["error"].get<std::string>().find("keepalive"), std::string::npos) << done.dump();
  Reply r = Call(*client_, "GET", "/api/v1/runs/" + std::to_string(run));
  EXPECT_EQ(r.body["outcome"], "aborted");
  Reply traj =
      Call(*client_, "GET", "/api/v1/runs/" + std::to_string(run) + "/trajectory?episode=1");
  EXPECT_GE(traj.body["steps"].size(), 15u);
}

TEST_F(FlightTest, AServerKilledMidFlightLeavesTheDroneLanded) {
  Reply created = LaunchFlight(R"(, "max_steps": 100000)");
  ASSERT_EQ(created.status, 201) << created.text;
  const int64_t job = created.body["id"], run = created.body["run_id"];
  server::wstest::TestWsClient live(server_->ws_port());
  ASSERT_TRUE(live.Connect("/ws?topics=run:" + std::to_string(run) + "&since=0").ok);
  ASSERT_TRUE(WaitForState(&live, "flying"));
  server_->Stop(SIGKILL);
  // The job sees its stdin close, lands and says so in its own log.
  const std::string log = server_->data_dir() + "/jobs/job-" + std::to_string(job) + "/stderr.log";
  std::string text;
  testutil::WaitUntil(
      [&] {
        text = ReadFile(log);
        return text.find("safe_command_latency_ms") != std::string::npos;
      },
      /*timeout_s=*/10.0, /*poll_ms=*/100);
  EXPECT_NE(text.find("landing: the controlling process is gone"), std::string::npos) << text;
  EXPECT_NE(text.find("artiqn flight: landed"), std::string::npos) << text;
  const size_t at = text.find("safe_command_latency_ms\":");
  ASSERT_NE(at, std::string::npos) << text;
  EXPECT_LT(std::stod(text.substr(at + 25)), 200.0) << text;
}

// The Crazyflie path: the flight job speaks CRTP over UDP to the firmware emulator, here in the
// test process so its state can be read directly.
class CrazyflieFlightTest : public FlightTest {
 protected:
  void SetUp() override {
    FlightTest::SetUp();
    engine::StatusOr<engine::World> world = engine::ParseMapJson(kWideMap);
    ASSERT_TRUE(world.ok()) << world.status().ToString();
    emulator_ = std::make_unique<hw::FakeCrazyflie>(*world, hw::FakeCrazyflieConfig{});
    ASSERT_TRUE(emulator_->Start().ok());
  }
  Reply LaunchCrazyflie(const std::string& extra_config) {
    return LaunchFlight(R"(, "drone": ")" + emulator_->uri() + "\"" + extra_config);
  }
  std::unique_ptr<hw::FakeCrazyflie> emulator_;
};

TEST_F(CrazyflieFlightTest, AFlightOverCrtpTakesOffFliesAndLands) {
  Reply created = LaunchCrazyflie(R"(, "max_steps": 20)");
  ASSERT_EQ(created.status, 201) << created.text;
  const json done = WaitJob(*client_, created.body["id"], 60);
  ASSERT_EQ(done["status"], "succeeded") << done.dump();
  // The job's last packets may still be in the emulator's socket when the job is reported done.
  EXPECT_GE(testutil::WaitUntil([&] { return !emulator_->state().motors_on; }, 1.0), 0.0)
      << "motors still on 1 s after the job ended";
  const hw::FakeCrazyflieState s = emulator_->state();
  EXPECT_GE(s.estimator_resets, 1);
  EXPECT_GE(s.setpoints, 20);  // the policy's commands arrived as setpoints
  EXPECT_FALSE(s.flying);      // landed at the end
  EXPECT_FALSE(s.motors_on);
  const int64_t run = created.body["run_id"];
  Reply traj =
      Call(*client_, "GET", "/api/v1/runs/" + std::to_string(run) + "/trajectory?episode=1");
  ASSERT_EQ(traj.body["steps"].size(), 20u);
  // Positions come from the drone's estimate, shifted to the world's start: near (0, -3).
  EXPECT_NEAR(traj.body["steps"][0]["x"].get<double>(), 0.0, 0.3);
  EXPECT_NEAR(traj.body["steps"][0]["y"].get<double>(), -3.0, 0.3);
}

TEST_F(CrazyflieFlightTest, AKilledFlightJobLeavesTheDroneToItsWatchdog) {
  // Nothing in the dead process can land the drone: the firmware's watchdog must stop it.
  Reply created = LaunchCrazyflie(R"(, "max_steps": 100000)");
  ASSERT_EQ(created.status, 201) << created.text;
  const int64_t job = created.body["id"], run = created.body["run_id"];
  server::wstest::TestWsClient live(server_->ws_port());
  ASSERT_TRUE(live.Connect("/ws?topics=run:" + std::to_string(run) + "&since=0").ok);
  ASSERT_TRUE(WaitForState(&live, "flying"));
  // Killed while the pilot's setpoints stream in, as in a real flight, not during the take-off.
  ASSERT_GE(testutil::WaitUntil(
                [&] {
                  const hw::FakeCrazyflieState s = emulator_->state();
                  return s.mode == hw::FakeFlightMode::kLowLevel && s.setpoints >= 5;
                },
                /*timeout_s=*/10.0),
            0.0);
  ASSERT_TRUE(emulator_->state().flying);
  const json running = Call(*client_, "GET", "/api/v1/jobs/" + std::to_string(job)).body;
  ASSERT_TRUE(running["pid"].is_number()) << running.dump();
  kill(running["pid"].get<int>(), SIGKILL);
  const auto killed = std::chrono::steady_clock::now();
  auto since_ms = [&killed] {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - killed)
        .count();
  };
  EXPECT_GE(testutil::WaitUntil(
                [&] { return emulator_->state().mode == hw::FakeFlightMode::kLevelOut; }, 3.0),
            0.0);
  EXPECT_LT(since_ms(), 500.0 + 150.0);  // 500 ms watchdog, plus the last setpoint's age
  testutil::WaitUntil([&] { return !emulator_->state().motors_on; }, 5.0);
  EXPECT_FALSE(emulator_->state().motors_on);
  EXPECT_LT(since_ms(), 2000.0 + 150.0);
  EXPECT_EQ(WaitJob(*client_, job, 30)["status"], "failed");
}

}  // namespace
}  // namespace e2e
