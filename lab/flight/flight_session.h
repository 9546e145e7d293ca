// FlightSession: one live flight at the 10 Hz control period. Each tick: observe -> check safety
// -> policy (CVaR action, RTV, EWAF) -> command; every tick is reported as a FlightFrame.
// Safety first: a stalled loop, a slow or non-finite policy step, a stale or missing range or
// position, link loss, a geofence breach, low battery, a lost controlling client (lease) or an
// operator command ends the flight with a safe command (land, or an emergency stop where landing
// is impossible) and a reason. Reaching the goal hovers and lands.
// The session owns no I/O: the drone, the policy, the observer and the clock are handed in, so
// tests can drive every safety path with fakes, in simulated time, and measure how fast the safe
// command goes out.
#pragma once

#include <array>
#include <atomic>
#include <functional>
#include <mutex>
#include <string>
#include <vector>

#include "engine/env/world.h"
#include "engine/rl/pilot.h"
#include "hw/clock.h"
#include "hw/drone.h"

namespace flight {

struct FlightLimits {
  float control_period_s = 0.1f;
  float max_decide_s = 0.05f;       // a policy step slower than this is an overrun
  float max_sensor_age_s = 0.25f;   // older ranges or position are stale
  float stall_s = 0.3f;             // no tick completed for this long: the loop stalled
  float geofence_margin_m = 0.05f;  // fence = the arena shrunk by this margin
  float min_battery_v = 3.3f;       // below this: no take-off, and land when flying
  float lease_s = 0.0f;             // > 0: the controlling client must keep alive this often
  int max_steps = 600;              // then land with outcome timeout
};

struct FlightConfig {
  float height_m = 0.5f;
  float takeoff_s = 1.5f;
  float land_s = 1.5f;
  float goal_radius_m = 0.1f;  // d_f of the preset the model was trained in
  float laser_range_m = 4.0f;  // a missing (out-of-range) reading reads this, as in training
  double time_scale = 1.0;     // simulation speed-up: periods and limits shrink by it
  bool require_decks = true;   // pre-flight: Multi-ranger and Flow decks present
  FlightLimits limits;
};

enum class FlightState { kConnecting, kPreflight, kTakeoff, kFlying, kLanding, kLanded, kStopped };
const char* FlightStateName(FlightState state);

// reached: goal, then landed; landed: the operator (or a cancel) asked to land; collision: the
// drone hit something; timeout: max_steps; aborted: a safety trip or a failed pre-flight.
enum class FlightOutcome { kReached, kLanded, kCollision, kTimeout, kAborted };
const char* FlightOutcomeName(FlightOutcome outcome);

struct FlightFrame {
  int step = 0;
  double t_s = 0.0;  // since take-off, on the drone's clock
  hw::DroneState state;
  std::array<float, 4> lasers_m{};  // the ranges as the policy saw them
  engine::Decision decision;
  float cmd_vx_mps = 0.0f, cmd_vy_mps = 0.0f;
  hw::LinkStatus link;
  float decide_ms = 0.0f;
};

struct FlightResult {
  FlightOutcome outcome = FlightOutcome::kAborted;
  FlightState final_state = FlightState::kStopped;
  std::string reason;
  int steps = 0;
  double flight_time_s = 0.0;
  // Milliseconds on the session's clock (wall-clock time in a real flight) from the moment a
  // trip was detected to the first safe command (land, hover or emergency stop) leaving the
  // session; < 0 when no trip happened.
  double safe_command_latency_ms = -1.0;
};

class FlightObserver {
 public:
  virtual ~FlightObserver() = default;
  // Called from the control thread; must not block (queue and return).
  virtual void OnState(FlightState state, const std::string& reason) = 0;
  virtual void OnFrame(const FlightFrame& frame) = 0;
};

// The policy: one observation [px, py, d_g, r+x, r+y, r-x, r-y] in, one decision out.
using Policy = std::function<const engine::Decision&(const engine::Observation&)>;

enum class FlightOp { kLand, kEstop, kSetAlpha, kSetEta, kResumeArt, kKeepalive, kControllerLost };
// "land" | "estop" | "set_alpha" | "set_eta" | "resume_art" | "keepalive"; false when unknown.
bool ParseFlightOp(const std::string& name, FlightOp* op);

class FlightSession {
 public:
  // `pilot` may be null (tests with a bare policy): then set_alpha/set_eta/resume_art are
  // acknowledged but change nothing. The control period, the watchdog and every time limit run
  // on `clock`, which should be the drone's too when the drone is simulated. Nothing is owned;
  // all must outlive Run().
  FlightSession(hw::Drone* drone, Policy policy, engine::Pilot* pilot, const engine::World& world,
                const FlightConfig& config, FlightObserver* observer,
                hw::Clock* clock = hw::RealClock());

  // Blocks for the whole flight: connect, pre-flight, take-off, fly, land.
  FlightResult Run();

  // Thread-safe; takes effect at the next tick, except kEstop, which stops the motors on the
  // calling thread at once.
  void Post(FlightOp op, float value = 0.0f);

 private:
  struct Trip {
    bool tripped = false;
    FlightOutcome outcome = FlightOutcome::kAborted;
    std::string reason;
    bool land = true;         // false: emergency stop
    double detected_s = 0.0;  // on clock_
  };
  // The steps of Run: connect and check on the ground ("" when ready, else why not); one
  // control period (false when the flight must end: a trip, or the state check ended it).
  std::string Prepare();
  bool ControlStep(int step, double* t0_drone_s, FlightFrame* frame, FlightResult* result);
  void TripOnce(FlightOutcome outcome, const std::string& reason, bool land);
  bool CheckState(const hw::DroneState& s, int step);
  void ApplyCommands();
  void SafeStop(FlightResult* result);
  void Watchdog();
  void SetState(FlightState state, const std::string& reason = {});

  hw::Drone* drone_;
  Policy policy_;
  engine::Pilot* pilot_;
  engine::World world_;
  FlightConfig config_;
  FlightObserver* observer_;
  hw::Clock* clock_;

  std::mutex mutex_;  // guards commands_ and trip_
  std::vector<std::pair<FlightOp, float>> commands_;
  Trip trip_;
  std::atomic<double> last_tick_s_{0.0};  // times on clock_
  std::atomic<double> last_keepalive_s_{0.0};
  std::atomic<bool> armed_{false};  // the stall watchdog watches only while flying
  std::atomic<bool> finished_{false};
  std::atomic<bool> estopped_{false};
  std::atomic<double> safe_command_s_{0.0};  // 0: none yet
};

}  // namespace flight
