#include "fake_flight.h"

#include <algorithm>
#include <cmath>

namespace hw {
namespace {

constexpr float kGravity = 9.81f;
constexpr float kZTau = 0.15f;        // height response to a hover setpoint
constexpr float kLevelOutTau = 0.3f;  // velocity decay once levelled out (drag)

float Approach(float value, float target, float dt, float tau) {
  return value + (target - value) * std::min(1.0f, dt / tau);
}

}  // namespace

FakeFlight::FakeFlight(const engine::World& world, const FakeCrazyflieConfig& config)
    : world_(world), config_(config), x_(world.start.x), y_(world.start.y) {}

bool FakeFlight::motors_on() const {
  return mode_ == FakeFlightMode::kHighLevel || mode_ == FakeFlightMode::kLowLevel ||
         mode_ == FakeFlightMode::kLevelOut;
}

void FakeFlight::MotorsOff(FakeFlightMode mode) {
  mode_ = mode;
  low_level_priority_ = false;
}

void FakeFlight::EmergencyStop() { MotorsOff(FakeFlightMode::kLocked); }

void FakeFlight::OnSetpoint(const GenericSetpoint& sp, double now_s) {
  if (mode_ == FakeFlightMode::kLocked || mode_ == FakeFlightMode::kCrashed) return;
  ++setpoints_;
  last_setpoint_s_ = now_s;
  if (sp.type == SetpointType::kStop) {
    MotorsOff(FakeFlightMode::kIdle);
    return;
  }
  low_level_priority_ = true;
  mode_ = FakeFlightMode::kLowLevel;  // also ends a high-level plan
  switch (sp.type) {
    case SetpointType::kVelocityWorld:
    case SetpointType::kVelocityWorldLegacy:
      target_vx_ = sp.velocity.vx_mps;
      target_vy_ = sp.velocity.vy_mps;
      target_vz_ = sp.velocity.vz_mps;
      hold_z_ = false;
      break;
    case SetpointType::kHover:
    case SetpointType::kHoverLegacy:
      // Body frame; the emulated drone always has yaw 0, so body = world.
      target_vx_ = sp.hover.vx_mps;
      target_vy_ = sp.hover.vy_mps;
      target_z_ = sp.hover.z_m;
      hold_z_ = true;
      break;
    default:
      break;
  }
}

void FakeFlight::OnNotifySetpointsStop() { low_level_priority_ = false; }

uint8_t FakeFlight::OnHighLevel(const HlRequest& req, double now_s) {
  if (mode_ == FakeFlightMode::kLocked || mode_ == FakeFlightMode::kCrashed) return kErrnoBusy;
  if (req.command == HlCommand::kStop) {
    MotorsOff(FakeFlightMode::kIdle);
    return kErrnoOk;
  }
  // Accepted, but a low-level setpoint with higher priority keeps control (the firmware ignores
  // the planner's setpoints until notify-setpoints-stop).
  if (low_level_priority_) return kErrnoOk;
  plan_z0_ = z_;
  plan_z1_ = std::max(0.0f, req.take_off_land.height_m);
  plan_t0_ = now_s;
  plan_duration_ = std::max(0.05f, req.take_off_land.duration_s);
  plan_lands_ = req.command == HlCommand::kLand2;
  mode_ = FakeFlightMode::kHighLevel;
  return kErrnoOk;
}

void FakeFlight::Step(double now_s, double dt_s) {
  const float dt = static_cast<float>(dt_s);
  const float tau = std::max(1e-3f, config_.velocity_tau_s);
  // The watchdog counts from the last accepted low-level setpoint.
  if (mode_ == FakeFlightMode::kLowLevel || mode_ == FakeFlightMode::kLevelOut) {
    const double age_s = now_s - last_setpoint_s_;
    if (age_s > static_cast<double>(config_.watchdog_off_s)) {
      MotorsOff(FakeFlightMode::kLocked);
    } else if (age_s > static_cast<double>(config_.watchdog_level_out_s)) {
      mode_ = FakeFlightMode::kLevelOut;
    } else {
      mode_ = FakeFlightMode::kLowLevel;
    }
  }
  switch (mode_) {
    case FakeFlightMode::kLowLevel:
      vx_ = Approach(vx_, target_vx_, dt, tau);
      vy_ = Approach(vy_, target_vy_, dt, tau);
      vz_ = hold_z_ ? (target_z_ - z_) / kZTau : Approach(vz_, target_vz_, dt, tau);
      break;
    case FakeFlightMode::kLevelOut:  // roll = pitch = 0: no x/y control, drag slows it, z kept
      vx_ = Approach(vx_, 0.0f, dt, kLevelOutTau);
      vy_ = Approach(vy_, 0.0f, dt, kLevelOutTau);
      vz_ = hold_z_ ? (target_z_ - z_) / kZTau : 0.0f;
      break;
    case FakeFlightMode::kHighLevel: {
      // Hold x, y; z follows the plan (linear in time), then holds its end.
      vx_ = Approach(vx_, 0.0f, dt, tau);
      vy_ = Approach(vy_, 0.0f, dt, tau);
      const double u = std::clamp((now_s - plan_t0_) / plan_duration_, 0.0, 1.0);
      const float z_plan = plan_z0_ + static_cast<float>(u) * (plan_z1_ - plan_z0_);
      vz_ = (z_plan - z_) / kZTau;
      if (plan_lands_ && u >= 1.0 && z_ <= 0.03f) MotorsOff(FakeFlightMode::kIdle);  // landed
      break;
    }
    default:  // motors off: fall, and stop on the ground
      vz_ -= kGravity * dt;
      if (z_ <= 0.0f) vx_ = vy_ = 0.0f;
      break;
  }
  if (z_ <= 0.02f && vz_ <= 0.0f) vx_ = vy_ = 0.0f;  // on the ground nothing slides
  const float nx = x_ + vx_ * dt;
  const float ny = y_ + vy_ * dt;
  if ((nx != x_ || ny != y_) &&
      engine::SweptClearance(world_, {x_, y_}, {nx, ny}) <= config_.drone_radius_m) {
    vx_ = vy_ = 0.0f;
    MotorsOff(FakeFlightMode::kCrashed);
  } else {
    x_ = nx;
    y_ = ny;
  }
  z_ += vz_ * dt;
  if (z_ <= 0.0f) {
    z_ = 0.0f;
    if (vz_ < 0.0f) vz_ = 0.0f;
  }
}

}  // namespace hw
