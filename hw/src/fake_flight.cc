#include "fake_flight.h"

#include <algorithm>
#include <cmath>

namespace hw {
namespace {

constexpr float kGravity = 9.81f;
constexpr float kZTau = 0.15f;        // height (and planned position) tracking
constexpr float kLevelOutTau = 0.3f;  // velocity decay once levelled out (drag)
constexpr float kPi = 3.14159265f;
constexpr float kDegToRad = kPi / 180.0f;

float Approach(float value, float target, float dt, float tau) {
  return value + (target - value) * std::min(1.0f, dt / tau);
}

float WrapPi(float a) { return std::remainder(a, 2.0f * kPi); }

// The firmware's planner flies smooth polynomials (zero speed and acceleration at both ends);
// a quintic "smoothstep" has that shape.
double Smooth(double u) { return u * u * u * (10.0 - 15.0 * u + 6.0 * u * u); }

}  // namespace

FakeFlight::FakeFlight(const engine::World& world, const FakeCrazyflieConfig& config)
    : world_(world), config_(config), x_(world.start.x), y_(world.start.y) {}

bool FakeFlight::motors_on() const {
  return mode_ == FakeFlightMode::kHighLevel || mode_ == FakeFlightMode::kLowLevel ||
         mode_ == FakeFlightMode::kLevelOut;
}

float FakeFlight::yaw_deg() const { return WrapPi(yaw_rad_) / kDegToRad; }

void FakeFlight::MotorsOff(FakeFlightMode mode) {
  mode_ = mode;
  low_level_priority_ = false;
  yawrate_rps_ = 0.0f;
}

void FakeFlight::EmergencyStop() { MotorsOff(FakeFlightMode::kLocked); }

void FakeFlight::CutMotors() {
  if (motors_on()) MotorsOff(FakeFlightMode::kIdle);
}

bool FakeFlight::RecoverFromCrash() {
  if (mode_ != FakeFlightMode::kCrashed) return false;
  MotorsOff(FakeFlightMode::kIdle);
  return true;
}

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
      target_yawrate_rps_ = sp.velocity.yawrate_dps * kDegToRad;
      hold_z_ = false;
      break;
    case SetpointType::kHover:
    case SetpointType::kHoverLegacy: {
      // Body frame: rotated into the world by the heading the drone has now (the firmware's
      // controller does so every tick; setpoints come often enough for that not to matter).
      const float c = std::cos(yaw_rad_), s = std::sin(yaw_rad_);
      target_vx_ = c * sp.hover.vx_mps - s * sp.hover.vy_mps;
      target_vy_ = s * sp.hover.vx_mps + c * sp.hover.vy_mps;
      target_z_ = sp.hover.z_m;
      target_yawrate_rps_ = sp.hover.yawrate_dps * kDegToRad;
      hold_z_ = true;
      break;
    }
    default:
      break;
  }
}

void FakeFlight::OnNotifySetpointsStop() { low_level_priority_ = false; }

FakeFlight::Pose FakeFlight::PlanAt(double now_s) const {
  const double u = std::clamp((now_s - plan_t0_) / plan_duration_, 0.0, 1.0);
  const float s = static_cast<float>(plan_linear_ ? u : Smooth(u));
  Pose p;
  p.x = plan_from_.x + s * (plan_to_.x - plan_from_.x);
  p.y = plan_from_.y + s * (plan_to_.y - plan_from_.y);
  p.z = plan_from_.z + s * (plan_to_.z - plan_from_.z);
  p.yaw_rad = plan_from_.yaw_rad + s * WrapPi(plan_to_.yaw_rad - plan_from_.yaw_rad);
  return p;
}

void FakeFlight::Plan(const Pose& to, double duration_s, bool linear, bool lands, double now_s) {
  // A new plan starts where the current one has the drone now, or from where it is.
  plan_from_ = mode_ == FakeFlightMode::kHighLevel ? PlanAt(now_s) : Pose{x_, y_, z_, yaw_rad_};
  plan_to_ = to;
  plan_to_.z = std::max(0.0f, plan_to_.z);
  plan_t0_ = now_s;
  plan_duration_ = std::max(0.05, duration_s);
  plan_linear_ = linear;
  plan_lands_ = lands;
  mode_ = FakeFlightMode::kHighLevel;
  yawrate_rps_ = 0.0f;
}

uint8_t FakeFlight::OnHighLevel(const HlRequest& req, double now_s) {
  if (mode_ == FakeFlightMode::kLocked || mode_ == FakeFlightMode::kCrashed) return kErrnoBusy;
  if (req.command == HlCommand::kStop) {
    MotorsOff(FakeFlightMode::kIdle);
    return kErrnoOk;
  }
  // Accepted, but a low-level setpoint with higher priority keeps control (the firmware ignores
  // the planner's setpoints until notify-setpoints-stop).
  if (low_level_priority_) return kErrnoOk;
  const Pose from =
      mode_ == FakeFlightMode::kHighLevel ? PlanAt(now_s) : Pose{x_, y_, z_, yaw_rad_};
  Pose to = from;
  switch (req.command) {
    case HlCommand::kTakeOff2:
    case HlCommand::kLand2: {
      const HlTakeOffLand& c = req.take_off_land;
      to.z = c.height_m;
      if (!c.use_current_yaw) to.yaw_rad = c.yaw_rad;
      Plan(to, c.duration_s, false, req.command == HlCommand::kLand2, now_s);
      return kErrnoOk;
    }
    case HlCommand::kGoTo:
    case HlCommand::kGoTo2: {
      const HlGoTo& g = req.go_to;
      to = g.relative
               ? Pose{from.x + g.x_m, from.y + g.y_m, from.z + g.z_m, from.yaw_rad + g.yaw_rad}
               : Pose{g.x_m, g.y_m, g.z_m, g.yaw_rad};
      Plan(to, g.duration_s, g.linear, false, now_s);
      return kErrnoOk;
    }
    default:
      return kErrnoNoExec;
  }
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
      yawrate_rps_ = target_yawrate_rps_;
      break;
    case FakeFlightMode::kLevelOut:  // roll = pitch = 0, yaw rate 0: drag slows it, z kept
      vx_ = Approach(vx_, 0.0f, dt, kLevelOutTau);
      vy_ = Approach(vy_, 0.0f, dt, kLevelOutTau);
      vz_ = hold_z_ ? (target_z_ - z_) / kZTau : 0.0f;
      yawrate_rps_ = 0.0f;
      break;
    case FakeFlightMode::kHighLevel: {
      // Track the plan's pose; at its end hold it (or, when landing, stop the motors).
      const Pose p = PlanAt(now_s);
      vx_ = (p.x - x_) / kZTau;
      vy_ = (p.y - y_) / kZTau;
      vz_ = (p.z - z_) / kZTau;
      yaw_rad_ = p.yaw_rad;
      yawrate_rps_ = 0.0f;
      if (plan_lands_ && plan_finished(now_s) && z_ <= 0.03f) MotorsOff(FakeFlightMode::kIdle);
      break;
    }
    default:  // motors off: fall, and stop on the ground
      vz_ -= kGravity * dt;
      if (z_ <= 0.0f) vx_ = vy_ = 0.0f;
      break;
  }
  if (z_ <= 0.02f && vz_ <= 0.0f) vx_ = vy_ = 0.0f;  // on the ground nothing slides
  yaw_rad_ = WrapPi(yaw_rad_ + yawrate_rps_ * dt);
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
