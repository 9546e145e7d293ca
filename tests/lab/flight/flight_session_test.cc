// The flight session's safety paths, each driven on a real SimDrone in simulated time: drone,
// session and test share one hw::SimClock, so the control period, the watchdog's polls and every
// limit fall at the same simulated instants on every run, however loaded the machine. A policy
// that is slow or stuck sleeps on that clock for as long as it takes. A recording wrapper
// timestamps every call the session makes, so "the first safe command within 200 ms" is measured
// from outside the session, from the moment the test breaks something.
#include "lab/flight/flight_session.h"

#include <cmath>
#include <mutex>
#include <thread>

#include <gtest/gtest.h>

#include "engine/env/geometry.h"
#include "engine/nn/iqn_net.h"
#include "engine/rl/pilot.h"
#include "hw/clock.h"
#include "hw/sim_drone.h"

namespace flight {
namespace {

engine::World OpenWorld() {
  engine::World w;
  w.arena_half_width_m = 4.0f;
  w.start = {0.0f, -3.0f};
  w.goal = {0.0f, 3.0f};
  w.BuildSegments();
  return w;
}

// The SimDrone, with the time (on its clock) of the first safe command.
class RecordingDrone : public hw::Drone {
 public:
  RecordingDrone(const engine::World& world, const hw::SimDroneConfig& config, hw::Clock* clock)
      : sim(world, config, clock), clock_(clock) {}
  std::string Describe() const override { return "recording sim"; }
  hw::Status Connect() override { return sim.Connect(); }
  hw::StatusOr<hw::PreflightInfo> Preflight() override { return sim.Preflight(); }
  hw::Status TakeOff(float h, float d) override {
    took_off = true;
    return sim.TakeOff(h, d);
  }
  hw::StatusOr<hw::DroneState> Observe() override { return sim.Observe(); }
  hw::Status CommandVelocity(float vx, float vy) override {
    if (vx == 0.0f && vy == 0.0f) MarkSafe("hover");
    ++velocity_commands;
    return sim.CommandVelocity(vx, vy);
  }
  hw::Status Land(float d) override {
    MarkSafe("land");
    landed_called = true;
    return sim.Land(d);
  }
  void EmergencyStop() override {
    MarkSafe("estop");
    estop_called = true;
    sim.EmergencyStop();
  }
  hw::LinkStatus link() const override { return sim.link(); }
  void Disconnect() override { sim.Disconnect(); }

  // Milliseconds from `since_s` to the first safe command (-1 when none came).
  double SafeLatencyMs(double since_s) {
    std::lock_guard<std::mutex> lock(mu);
    return first_safe_s < 0 ? -1.0 : (first_safe_s - since_s) * 1e3;
  }
  std::string first_safe_kind() {
    std::lock_guard<std::mutex> lock(mu);
    return first_safe;
  }

  hw::SimDrone sim;
  std::atomic<bool> took_off{false}, landed_called{false}, estop_called{false};
  std::atomic<int> velocity_commands{0};

 private:
  void MarkSafe(const char* kind) {
    std::lock_guard<std::mutex> lock(mu);
    if (first_safe_s < 0) {
      first_safe_s = clock_->Now();
      first_safe = kind;
    }
  }
  hw::Clock* clock_;
  std::mutex mu;
  double first_safe_s = -1.0;
  std::string first_safe;
};

class RecordingObserver : public FlightObserver {
 public:
  void OnState(FlightState state, const std::string&) override {
    std::lock_guard<std::mutex> lock(mu);
    states.push_back(state);
  }
  void OnFrame(const FlightFrame& frame) override {
    std::lock_guard<std::mutex> lock(mu);
    frames.push_back(frame);
  }
  std::mutex mu;
  std::vector<FlightState> states;
  std::vector<FlightFrame> frames;
};

// A scripted policy: fly at `speed` towards a target; hooks let a test break things at a step.
struct Script {
  engine::Vec2 target{0.0f, 3.0f};
  float speed_mps = 0.8f;
  int step = -1;  // call -1 is the session's warm-up decision on the ground
  std::function<void(int step, engine::Decision* d)> at_step;
  engine::Decision decision;

  Policy AsPolicy() {
    return [this](const engine::Observation& obs) -> const engine::Decision& {
      const float dx = target.x - obs[0], dy = target.y - obs[1];
      const float n = std::max(1e-6f, std::hypot(dx, dy));
      decision = engine::Decision();
      decision.velocity_mps = {speed_mps * dx / n, speed_mps * dy / n};
      if (at_step) at_step(step, &decision);
      ++step;
      return decision;
    };
  }
};

FlightConfig FastConfig() {
  FlightConfig c;
  c.takeoff_s = 0.3f;
  c.land_s = 0.3f;
  c.goal_radius_m = 0.2f;
  return c;
}

struct Flight {
  explicit Flight(engine::World w = OpenWorld(), hw::SimDroneConfig sim = {},
                  FlightConfig config = FastConfig())
      : world(std::move(w)), drone(world, sim, &clock), cfg(config) {}
  FlightResult Run(engine::Pilot* pilot = nullptr) {
    session = std::make_unique<FlightSession>(&drone, script.AsPolicy(), pilot, world, cfg,
                                              &observer, &clock);
    return session->Run();
  }
  engine::World world;
  hw::SimClock clock;
  RecordingDrone drone;
  FlightConfig cfg;
  Script script;
  RecordingObserver observer;
  std::unique_ptr<FlightSession> session;
};

TEST(FlightSessionTest, ReachesTheGoalHoversAndLands) {
  Flight f;
  const FlightResult r = f.Run();
  EXPECT_EQ(r.outcome, FlightOutcome::kReached) << r.reason;
  EXPECT_EQ(r.final_state, FlightState::kLanded);
  EXPECT_EQ(f.drone.first_safe_kind(), "hover");  // hover before the landing
  EXPECT_TRUE(f.drone.landed_called);
  EXPECT_FALSE(f.drone.estop_called);
  const hw::DroneState truth = f.drone.sim.Truth();
  EXPECT_FALSE(truth.flying);
  EXPECT_LT(std::hypot(truth.x_m - 0.0f, truth.y_m - 3.0f), 0.4f);
  ASSERT_GT(f.observer.frames.size(), 30u);  // 6 m at 0.8 m/s is ~75 ticks
  EXPECT_GT(f.observer.frames.back().state.y_m, f.observer.frames.front().state.y_m + 5.0f);
  EXPECT_EQ(f.observer.states.front(), FlightState::kConnecting);
  EXPECT_EQ(f.observer.states.back(), FlightState::kLanded);
}

TEST(FlightSessionTest, NonFinitePolicyOutputLandsWithoutSendingIt) {
  Flight f;
  double broke_at = 0;
  f.script.at_step = [&](int step, engine::Decision* d) {
    if (step == 10) {
      broke_at = f.clock.Now();
      d->velocity_mps.x = std::numeric_limits<float>::quiet_NaN();
      d->finite = false;
    }
  };
  const FlightResult r = f.Run();
  EXPECT_EQ(r.outcome, FlightOutcome::kAborted);
  EXPECT_NE(r.reason.find("non-finite"), std::string::npos) << r.reason;
  EXPECT_EQ(r.final_state, FlightState::kLanded);
  EXPECT_EQ(f.drone.velocity_commands, 10 + 1);  // 10 real commands, then the hover
  EXPECT_LT(f.drone.SafeLatencyMs(broke_at), 200.0);
  EXPECT_GE(f.drone.SafeLatencyMs(broke_at), 0.0);
}

TEST(FlightSessionTest, PolicyOverrunLands) {
  Flight f;
  double broke_at = 0;
  f.script.at_step = [&](int step, engine::Decision*) {
    if (step == 5) {
      broke_at = f.clock.Now();
      f.clock.SleepFor(0.08);  // > max_decide_s = 50 ms
    }
  };
  const FlightResult r = f.Run();
  EXPECT_EQ(r.outcome, FlightOutcome::kAborted);
  EXPECT_NE(r.reason.find("overran"), std::string::npos) << r.reason;
  EXPECT_EQ(r.final_state, FlightState::kLanded);
  EXPECT_LT(f.drone.SafeLatencyMs(broke_at), 200.0);
}

TEST(FlightSessionTest, ASlowFirstDecisionIsPaidOnTheGround) {
  // First calls pay for cold caches and buffers; the warm-up decision before take-off absorbs
  // that, so the first airborne step is not an overrun.
  Flight f;
  f.cfg.limits.max_steps = 5;
  f.script.at_step = [&](int step, engine::Decision*) {
    if (step == -1) f.clock.SleepFor(0.08);
  };
  const FlightResult r = f.Run();
  EXPECT_EQ(r.outcome, FlightOutcome::kTimeout) << r.reason;
  EXPECT_EQ(f.observer.frames.size(), 5u);
}

TEST(FlightSessionTest, StalledLoopCutsTheMotorsFromTheWatchdog) {
  Flight f;
  double broke_at = 0;
  f.script.at_step = [&](int step, engine::Decision*) {
    if (step == 5) {
      broke_at = f.clock.Now();
      f.clock.SleepFor(0.7);  // the loop is stuck
    }
  };
  const FlightResult r = f.Run();
  EXPECT_EQ(r.outcome, FlightOutcome::kAborted);
  EXPECT_NE(r.reason.find("stalled"), std::string::npos) << r.reason;
  EXPECT_EQ(r.final_state, FlightState::kStopped);
  EXPECT_EQ(f.drone.first_safe_kind(), "estop");
  // stall_s (300 ms) passes before a stall can be told from a slow tick; then it acts at once.
  EXPECT_LT(f.drone.SafeLatencyMs(broke_at), 300.0 + 200.0);
  EXPECT_FALSE(f.drone.sim.Truth().flying);
}

TEST(FlightSessionTest, StaleRangesLand) {
  Flight f;
  double broke_at = 0;
  f.script.at_step = [&](int step, engine::Decision*) {
    if (step == 8) {
      broke_at = f.clock.Now();
      f.drone.sim.set_ranges_frozen(true);
    }
  };
  const FlightResult r = f.Run();
  EXPECT_EQ(r.outcome, FlightOutcome::kAborted);
  EXPECT_NE(r.reason.find("stale or missing range"), std::string::npos) << r.reason;
  EXPECT_EQ(r.final_state, FlightState::kLanded);
  // Staleness exists only once a reading is older than max_sensor_age_s; then 200 ms at most.
  const double limit_ms = 1e3 * static_cast<double>(f.cfg.limits.max_sensor_age_s);
  EXPECT_LT(f.drone.SafeLatencyMs(broke_at), limit_ms + 200.0);
  EXPECT_GE(f.drone.SafeLatencyMs(broke_at), limit_ms - 1.0);
}

TEST(FlightSessionTest, StalePositionLands) {
  Flight f;
  double broke_at = 0;
  f.script.at_step = [&](int step, engine::Decision*) {
    if (step == 8) {
      broke_at = f.clock.Now();
      f.drone.sim.set_position_frozen(true);
    }
  };
  const FlightResult r = f.Run();
  EXPECT_EQ(r.outcome, FlightOutcome::kAborted);
  EXPECT_NE(r.reason.find("stale position"), std::string::npos) << r.reason;
  EXPECT_EQ(r.final_state, FlightState::kLanded);
  const double limit_ms = 1e3 * static_cast<double>(f.cfg.limits.max_sensor_age_s);
  EXPECT_LT(f.drone.SafeLatencyMs(broke_at), limit_ms + 200.0);
}

TEST(FlightSessionTest, LinkLossStopsAndTheDroneHoldsStillOnItsOwn) {
  Flight f;
  double broke_at = 0;
  f.script.at_step = [&](int step, engine::Decision*) {
    if (step == 10) {
      broke_at = f.clock.Now();
      f.drone.sim.set_link_up(false);
    }
  };
  const FlightResult r = f.Run();
  EXPECT_EQ(r.outcome, FlightOutcome::kAborted);
  EXPECT_NE(r.reason.find("link lost"), std::string::npos) << r.reason;
  // Landing needs the link: the session falls back to an emergency stop.
  EXPECT_EQ(r.final_state, FlightState::kStopped);
  EXPECT_TRUE(f.drone.estop_called);
  EXPECT_LT(f.drone.SafeLatencyMs(broke_at), 200.0);
}

TEST(FlightSessionTest, DroneWatchdogStopsItWhenNoCommandsArrive) {
  // The last line of defence when the whole controller dies: the drone's own watchdog.
  hw::SimClock clock;
  hw::SimDrone sim(OpenWorld(), {}, &clock);
  ASSERT_TRUE(sim.Connect().ok());
  ASSERT_TRUE(sim.TakeOff(0.5f, 0.2f).ok());
  ASSERT_TRUE(sim.CommandVelocity(0.0f, 0.8f).ok());
  clock.SleepFor(0.3);
  EXPECT_GT(sim.Truth().vy_mps, 0.5f);  // flying at the commanded speed
  clock.SleepFor(0.7);
  EXPECT_LT(std::abs(sim.Truth().vy_mps), 0.1f);  // > 0.5 s silent: slowing to a stop
  EXPECT_TRUE(sim.Truth().flying);
  clock.SleepFor(1.1);
  EXPECT_FALSE(sim.Truth().flying);  // > 2 s silent: motors off
}

TEST(FlightSessionTest, GeofenceBreachLandsBeforeTheWall) {
  Flight f;
  f.cfg.limits.geofence_margin_m = 0.4f;
  f.script.target = {-10.0f, -3.0f};  // straight at the -x wall
  const FlightResult r = f.Run();
  EXPECT_EQ(r.outcome, FlightOutcome::kAborted);
  EXPECT_NE(r.reason.find("geofence"), std::string::npos) << r.reason;
  EXPECT_EQ(r.final_state, FlightState::kLanded);
  EXPECT_FALSE(f.drone.sim.Truth().crashed);
}

TEST(FlightSessionTest, CollisionIsReportedAndTheMotorsStop) {
  engine::World w = OpenWorld();
  w.obstacles.push_back(engine::MakeRect(0.0f, -1.0f, 2.0f, 0.2f));  // across the way
  w.BuildSegments();
  Flight f(w);
  const FlightResult r = f.Run();
  EXPECT_EQ(r.outcome, FlightOutcome::kCollision) << r.reason;
  EXPECT_EQ(r.final_state, FlightState::kStopped);
  EXPECT_TRUE(f.drone.sim.Truth().crashed);
}

TEST(FlightSessionTest, ControllerLossLands) {
  Flight f;
  double broke_at = 0;
  f.script.at_step = [&](int step, engine::Decision*) {
    if (step == 6) {
      broke_at = f.clock.Now();
      // As the job does on stdin EOF, from another thread. It takes part in the clock until it
      // has posted, so the post lands before the next tick however late the OS runs it.
      f.clock.AddParticipant();
      std::thread([&] {
        f.session->Post(FlightOp::kControllerLost);
        f.clock.RemoveParticipant();
      }).detach();
    }
  };
  const FlightResult r = f.Run();
  EXPECT_EQ(r.outcome, FlightOutcome::kAborted);
  EXPECT_NE(r.reason.find("controlling process"), std::string::npos) << r.reason;
  EXPECT_EQ(r.final_state, FlightState::kLanded);
  EXPECT_LT(f.drone.SafeLatencyMs(broke_at), 200.0);
}

TEST(FlightSessionTest, ExpiredClientLeaseLandsAndKeepalivesHoldIt) {
  {
    Flight f;
    f.cfg.limits.lease_s = 0.3f;  // nobody keeps it alive
    const FlightResult r = f.Run();
    EXPECT_EQ(r.outcome, FlightOutcome::kAborted);
    EXPECT_NE(r.reason.find("keepalive"), std::string::npos) << r.reason;
    EXPECT_LT(r.steps, 6);
  }
  {
    Flight f;
    f.cfg.limits.lease_s = 0.3f;
    f.script.at_step = [&](int, engine::Decision*) { f.session->Post(FlightOp::kKeepalive); };
    const FlightResult r = f.Run();
    EXPECT_EQ(r.outcome, FlightOutcome::kReached) << r.reason;
  }
}

TEST(FlightSessionTest, OperatorEmergencyStopActsOnTheCallingThread) {
  Flight f;
  double pressed_at = 0;
  f.script.at_step = [&](int step, engine::Decision*) {
    if (step == 5) {
      std::thread([&] {
        pressed_at = f.clock.Now();
        f.session->Post(FlightOp::kEstop);
      }).join();
    }
  };
  const FlightResult r = f.Run();
  EXPECT_EQ(r.outcome, FlightOutcome::kAborted);
  EXPECT_EQ(r.final_state, FlightState::kStopped);
  EXPECT_EQ(f.drone.first_safe_kind(), "estop");
  EXPECT_LT(f.drone.SafeLatencyMs(pressed_at), 20.0);
  EXPECT_FALSE(f.drone.landed_called);
}

TEST(FlightSessionTest, OperatorLandAndTimeoutEndLanded) {
  {
    Flight f;
    f.script.at_step = [&](int step, engine::Decision*) {
      if (step == 5) f.session->Post(FlightOp::kLand);
    };
    const FlightResult r = f.Run();
    EXPECT_EQ(r.outcome, FlightOutcome::kLanded);
    EXPECT_EQ(r.final_state, FlightState::kLanded);
  }
  {
    Flight f;
    f.cfg.limits.max_steps = 7;
    const FlightResult r = f.Run();
    EXPECT_EQ(r.outcome, FlightOutcome::kTimeout);
    EXPECT_EQ(r.steps, 7);
    EXPECT_EQ(r.final_state, FlightState::kLanded);
  }
}

TEST(FlightSessionTest, PreflightRefusesLowBatteryAndMissingDecks) {
  {
    hw::SimDroneConfig sim;
    sim.battery_v = 3.0f;
    Flight f(OpenWorld(), sim);
    const FlightResult r = f.Run();
    EXPECT_EQ(r.outcome, FlightOutcome::kAborted);
    EXPECT_NE(r.reason.find("battery"), std::string::npos) << r.reason;
    EXPECT_FALSE(f.drone.took_off);
  }
  {
    hw::SimDroneConfig sim;
    sim.multiranger_deck = false;
    Flight f(OpenWorld(), sim);
    const FlightResult r = f.Run();
    EXPECT_NE(r.reason.find("Multi-ranger"), std::string::npos) << r.reason;
    EXPECT_FALSE(f.drone.took_off);
  }
}

TEST(FlightSessionTest, AlphaAndArtCommandsReachThePilot) {
  engine::NetSpec spec;
  spec.hidden = 32;
  engine::IqnNet net(spec);
  engine::Rng init(7);
  net.Init(&init);
  engine::PilotConfig pc;
  pc.adaptive = true;
  pc.k_policy = 8;
  engine::Pilot pilot(&net, pc);
  engine::Rng rng(3);
  Flight f;
  f.cfg.limits.max_steps = 12;
  std::vector<float> alphas;
  bool warmed_up = false;
  // The decisions come from a real (untrained) pilot; commands are posted mid-flight.
  Policy policy = [&](const engine::Observation& obs) -> const engine::Decision& {
    if (!warmed_up) {  // the session's warm-up decision on the ground
      warmed_up = true;
      return pilot.Decide(obs, &rng);
    }
    const size_t step = alphas.size();
    if (step == 3) f.session->Post(FlightOp::kSetAlpha, 0.25f);
    if (step == 8) f.session->Post(FlightOp::kResumeArt);
    const engine::Decision& d = pilot.Decide(obs, &rng);
    alphas.push_back(d.alpha);
    return d;
  };
  f.session = std::make_unique<FlightSession>(&f.drone, policy, &pilot, f.world, f.cfg, &f.observer,
                                              &f.clock);
  const FlightResult r = f.session->Run();
  EXPECT_EQ(r.outcome, FlightOutcome::kTimeout) << r.reason;
  ASSERT_EQ(alphas.size(), 12u);
  // A command posted during tick n takes effect at tick n + 1.
  for (size_t i = 0; i <= 3; ++i) EXPECT_NE(alphas[i], 0.25f) << i;
  for (size_t i = 4; i <= 8; ++i) EXPECT_FLOAT_EQ(alphas[i], 0.25f) << i;
  EXPECT_TRUE(pilot.config().adaptive);  // resume_art turned EWAF back on
  for (size_t i = 9; i < 12; ++i) EXPECT_NE(alphas[i], 0.25f) << i;
}

}  // namespace
}  // namespace flight
