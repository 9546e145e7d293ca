// FakeFlight: the emulator's flight model, without any protocol: first-order velocity response,
// a high-level take-off/land planner, the firmware's setpoint priorities and watchdog, gravity
// when the motors are off, and crash detection against an engine World. Not thread-safe.
#pragma once

#include "engine/env/world.h"
#include "hw/crtp_commander.h"
#include "hw/fake_crazyflie.h"

namespace hw {

class FakeFlight {
 public:
  FakeFlight(const engine::World& world, const FakeCrazyflieConfig& config);

  void Step(double now_s, double dt_s);
  // Low-level setpoints (port 7): accepted unless locked or crashed.
  void OnSetpoint(const GenericSetpoint& sp, double now_s);
  void OnNotifySetpointsStop();
  // High-level commands; returns the errno for the reply (0, or EBUSY when locked/crashed).
  uint8_t OnHighLevel(const HlRequest& req, double now_s);
  void EmergencyStop();  // stabilizer.stop: motors off, locked

  float x() const { return x_; }
  float y() const { return y_; }
  float z() const { return z_; }
  float vx() const { return vx_; }
  float vy() const { return vy_; }
  float vz() const { return vz_; }
  FakeFlightMode mode() const { return mode_; }
  bool motors_on() const;
  bool flying() const { return motors_on() && z_ > 0.02f; }
  int setpoints() const { return setpoints_; }
  double last_setpoint_s() const { return last_setpoint_s_; }

 private:
  void MotorsOff(FakeFlightMode mode);

  const engine::World& world_;
  const FakeCrazyflieConfig& config_;
  float x_, y_, z_ = 0.0f, vx_ = 0.0f, vy_ = 0.0f, vz_ = 0.0f;
  FakeFlightMode mode_ = FakeFlightMode::kIdle;
  bool low_level_priority_ = false;  // a CRTP setpoint holds priority over the planner
  // Low-level targets (world frame).
  float target_vx_ = 0.0f, target_vy_ = 0.0f, target_z_ = 0.0f, target_vz_ = 0.0f;
  bool hold_z_ = true;  // hover setpoints hold target_z_, velocity setpoints follow target_vz_
  // High-level plan: z from plan_z0_ to plan_z1_ over [plan_t0_, plan_t0_ + plan_duration_].
  float plan_z0_ = 0.0f, plan_z1_ = 0.0f;
  double plan_t0_ = 0.0, plan_duration_ = 1.0;
  bool plan_lands_ = false;
  double last_setpoint_s_ = -1.0;
  int setpoints_ = 0;
};

}  // namespace hw
