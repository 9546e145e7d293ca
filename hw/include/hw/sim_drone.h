// SimDrone: a Drone flying in real time (or `time_scale` times faster) in an engine World, on
// the clock it is given (tests give it simulated time, see hw/clock.h). The sim-to-real gap is a
// set of knobs: command latency, a first-order velocity response, ranger noise and dropouts,
// position noise. Like the Crazyflie firmware it has a setpoint watchdog (no command for 0.5 s:
// hold still; 2 s: motors off), so a dead controller cannot fly it into a wall. Physics advances
// lazily on every call, in fixed sub-steps, so the result does not depend on how often it is
// polled. Failure knobs (link down, frozen sensors) let tests prove the flight session's safety
// paths.
#pragma once

#include <atomic>
#include <deque>
#include <mutex>

#include "engine/env/world.h"
#include "engine/rng.h"
#include "engine/status.h"
#include "hw/clock.h"
#include "hw/drone.h"

namespace hw {

struct SimDroneConfig {
  float command_latency_s = 0.05f;  // radio + firmware delay before a setpoint acts
  float velocity_tau_s = 0.15f;     // first-order velocity response time constant
  float range_noise_sd_m = 0.01f;
  float range_dropout_prob = 0.0f;  // chance that one range reading is missing
  float position_noise_sd_m = 0.0f;
  float laser_range_m = 4.0f;    // beyond this the ranger reports no reading (NaN)
  float drone_radius_m = 0.05f;  // touching an obstacle with this disc is a crash
  float watchdog_hold_s = 0.5f;  // firmware: no setpoint for this long -> zero velocity
  float watchdog_off_s = 2.0f;   // ... and for this long -> motors off
  double time_scale = 1.0;       // simulated seconds per second of the clock
  float battery_v = 4.0f;
  bool multiranger_deck = true;
  bool flow_deck = true;
  uint64_t seed = 1;
};
// The knobs' limits, read by ValidateSimDroneConfig and by the flight config's JSON reader.
inline constexpr float kSimMaxLatency_s = 1.0f;
inline constexpr float kSimMaxVelocityTau_s = 2.0f;
inline constexpr float kSimMaxNoiseSd_m = 1.0f;  // ranges and position
inline constexpr float kSimMaxBattery_v = 5.0f;
inline constexpr double kSimMinTimeScale = 0.1;
inline constexpr double kSimMaxTimeScale = 20.0;
// InvalidArgument naming the knob as the flight config spells it ("latency_s", "time_scale").
engine::Status ValidateSimDroneConfig(const SimDroneConfig& config);

class SimDrone : public Drone {
 public:
  // `clock` is not owned and must outlive the drone.
  SimDrone(const engine::World& world, const SimDroneConfig& config, Clock* clock = RealClock());

  std::string Describe() const override { return "sim"; }
  Status Connect() override;
  StatusOr<PreflightInfo> Preflight() override;
  Status TakeOff(float height_m, float duration_s) override;
  StatusOr<DroneState> Observe() override;
  Status CommandVelocity(float vx_mps, float vy_mps) override;
  Status Land(float duration_s) override;
  void EmergencyStop() override;
  LinkStatus link() const override;
  void Disconnect() override;

  // Failure knobs for tests and demos (any thread).
  void set_link_up(bool up) { link_up_ = up; }
  void set_ranges_frozen(bool frozen) { ranges_frozen_ = frozen; }
  void set_position_frozen(bool frozen) { position_frozen_ = frozen; }
  // The simulator's truth (tests).
  DroneState Truth();
  int commands_received() const { return commands_received_; }
  bool emergency_stopped() const { return emergency_stopped_; }

 private:
  struct Pending {
    double apply_at_s;
    float vx, vy;
  };
  double SimNow() const;
  void AdvanceLocked(double to_s);
  void SleepSim(double sim_s) const;

  const engine::World world_;
  const SimDroneConfig config_;
  Clock* const clock_;
  const double start_clock_s_;
  mutable std::mutex mutex_;
  engine::Rng rng_;
  double sim_s_ = 0.0;  // physics time
  float x_ = 0, y_ = 0, z_ = 0, vx_ = 0, vy_ = 0, cmd_vx_ = 0, cmd_vy_ = 0;
  float target_z_ = 0, z_rate_mps_ = 0;
  bool connected_ = false, flying_ = false, crashed_ = false, landing_ = false;
  double last_setpoint_s_ = 0.0;
  std::deque<Pending> pending_;
  DroneState last_sensed_;  // what the sensors last delivered (frozen knobs keep it)
  std::atomic<bool> link_up_{true}, ranges_frozen_{false}, position_frozen_{false};
  std::atomic<int> commands_received_{0};
  std::atomic<bool> emergency_stopped_{false};
};

}  // namespace hw
