// FakeFlight: the emulator's flight model, without any protocol: first-order velocity response,
// yaw from the commanded yaw rate (hover setpoints are body frame), a high-level planner (take-off,
// land and go-to along a smooth or linear path), the firmware's setpoint priorities and watchdog,
// gravity when the motors are off, and crash detection against an engine World. World frame
// throughout; the caller converts from the estimator's frame. Not thread-safe.
#pragma once

#include "engine/env/world.h"
#include "hw/crtp_commander.h"
#include "hw/fake_crazyflie.h"

namespace hw {

class FakeFlight {
 public:
  FakeFlight(const engine::World& world, const FakeCrazyflieConfig& config);

  void Step(double now_s, double dt_s);
  // Low-level setpoints (port 7, and port 3 with zero thrust as a stop): accepted unless locked
  // or crashed. The caller has checked that the supervisor allows flight.
  void OnSetpoint(const GenericSetpoint& sp, double now_s);
  void OnNotifySetpointsStop();
  // High-level commands, go-to positions in the world frame (relative ones are offsets); returns
  // the errno for the reply (0, or EBUSY when locked/crashed).
  uint8_t OnHighLevel(const HlRequest& req, double now_s);
  void EmergencyStop();     // stabilizer.stop, supervisor e-stop: motors off, locked
  void CutMotors();         // disarmed: motors off, not latched
  bool RecoverFromCrash();  // crashed -> idle; false when not crashed

  float x() const { return x_; }
  float y() const { return y_; }
  float z() const { return z_; }
  float vx() const { return vx_; }
  float vy() const { return vy_; }
  float vz() const { return vz_; }
  float yaw_deg() const;
  FakeFlightMode mode() const { return mode_; }
  bool motors_on() const;
  bool flying() const { return motors_on() && z_ > 0.02f; }
  int setpoints() const { return setpoints_; }
  double last_setpoint_s() const { return last_setpoint_s_; }
  bool low_level_priority() const { return low_level_priority_; }
  bool plan_finished(double now_s) const {
    return mode_ == FakeFlightMode::kHighLevel && now_s >= plan_t0_ + plan_duration_;
  }

 private:
  struct Pose {
    float x = 0.0f, y = 0.0f, z = 0.0f, yaw_rad = 0.0f;
  };
  void MotorsOff(FakeFlightMode mode);
  // Starts a plan from the present pose (or the current plan's end when holding) to `to`.
  void Plan(const Pose& to, double duration_s, bool linear, bool lands, double now_s);
  Pose PlanAt(double now_s) const;

  const engine::World& world_;
  const FakeCrazyflieConfig& config_;
  float x_, y_, z_ = 0.0f, vx_ = 0.0f, vy_ = 0.0f, vz_ = 0.0f;
  float yaw_rad_ = 0.0f, yawrate_rps_ = 0.0f;  // counter-clockwise seen from above
  FakeFlightMode mode_ = FakeFlightMode::kIdle;
  bool low_level_priority_ = false;  // a CRTP setpoint holds priority over the planner
  // Low-level targets (world frame; hover setpoints are rotated from the body frame).
  float target_vx_ = 0.0f, target_vy_ = 0.0f, target_z_ = 0.0f, target_vz_ = 0.0f;
  float target_yawrate_rps_ = 0.0f;
  bool hold_z_ = true;  // hover setpoints hold target_z_, velocity setpoints follow target_vz_
  // High-level plan: from plan_from_ to plan_to_ over [plan_t0_, plan_t0_ + plan_duration_].
  Pose plan_from_, plan_to_;
  double plan_t0_ = 0.0, plan_duration_ = 1.0;
  bool plan_linear_ = false, plan_lands_ = false;
  double last_setpoint_s_ = -1.0;
  int setpoints_ = 0;
};

}  // namespace hw
