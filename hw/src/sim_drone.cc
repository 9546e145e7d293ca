#include "hw/sim_drone.h"

#include <cmath>
#include <cstdio>
#include <limits>

namespace hw {
namespace {

constexpr double kSubStepS = 0.005;  // physics sub-step: 5 ms, far below the 100 ms period

}  // namespace

engine::Status ValidateSimDroneConfig(const SimDroneConfig& c) {
  struct Knob {
    const char* field;
    double value, lo, hi;
  };
  const Knob knobs[] = {
      {"latency_s", c.command_latency_s, 0.0, kSimMaxLatency_s},
      {"tau_s", c.velocity_tau_s, 0.0, kSimMaxVelocityTau_s},
      {"range_noise_sd_m", c.range_noise_sd_m, 0.0, kSimMaxNoiseSd_m},
      {"range_dropout", c.range_dropout_prob, 0.0, 1.0},
      {"position_noise_sd_m", c.position_noise_sd_m, 0.0, kSimMaxNoiseSd_m},
      {"battery_v", c.battery_v, 0.0, kSimMaxBattery_v},
      {"time_scale", c.time_scale, kSimMinTimeScale, kSimMaxTimeScale},
  };
  for (const Knob& k : knobs) {
    if (!std::isfinite(k.value) || k.value < k.lo || k.value > k.hi) {
      char range[64];
      std::snprintf(range, sizeof(range), "must be in [%g, %g]", k.lo, k.hi);
      return engine::Status::InvalidArgument(k.field, range);
    }
  }
  return engine::Status::Ok();
}

SimDrone::SimDrone(const engine::World& world, const SimDroneConfig& config, Clock* clock)
    : world_(world),
      config_(config),
      clock_(clock),
      start_clock_s_(clock->Now()),
      rng_(config.seed) {
  x_ = world.start.x;
  y_ = world.start.y;
  last_sensed_.range_age_s.fill(std::numeric_limits<float>::infinity());
}

double SimDrone::SimNow() const { return (clock_->Now() - start_clock_s_) * config_.time_scale; }

void SimDrone::SleepSim(double sim_s) const { clock_->SleepFor(sim_s / config_.time_scale); }

void SimDrone::AdvanceLocked(double to_s) {
  while (sim_s_ + kSubStepS <= to_s) {
    sim_s_ += kSubStepS;
    while (!pending_.empty() && pending_.front().apply_at_s <= sim_s_) {
      cmd_vx_ = pending_.front().vx;
      cmd_vy_ = pending_.front().vy;
      last_setpoint_s_ = pending_.front().apply_at_s;
      pending_.pop_front();
    }
    if (!flying_) {
      vx_ = vy_ = 0.0f;
      continue;
    }
    const double quiet_s = sim_s_ - last_setpoint_s_;
    if (quiet_s > static_cast<double>(config_.watchdog_off_s)) {  // the firmware cuts the motors
      flying_ = false;
      z_ = 0.0f;
      continue;
    }
    const bool hold = quiet_s > static_cast<double>(config_.watchdog_hold_s) || landing_;
    const float target_vx = hold ? 0.0f : cmd_vx_;
    const float target_vy = hold ? 0.0f : cmd_vy_;
    const float k =
        config_.velocity_tau_s <= 0.0f
            ? 1.0f
            : static_cast<float>(
                  1.0 - std::exp(-kSubStepS / static_cast<double>(config_.velocity_tau_s)));
    vx_ += (target_vx - vx_) * k;
    vy_ += (target_vy - vy_) * k;
    const engine::Vec2 p0{x_, y_};
    const engine::Vec2 p1{x_ + vx_ * static_cast<float>(kSubStepS),
                          y_ + vy_ * static_cast<float>(kSubStepS)};
    if (engine::SweptClearance(world_, p0, p1) <= config_.drone_radius_m) {
      crashed_ = true;  // it hits and falls: a crash ends the flight
      flying_ = false;
      vx_ = vy_ = 0.0f;
      z_ = 0.0f;
      continue;
    }
    x_ = p1.x;
    y_ = p1.y;
    const float dz = z_rate_mps_ * static_cast<float>(kSubStepS);
    if (std::abs(target_z_ - z_) <= dz) {
      z_ = target_z_;
      if (landing_ && z_ <= 0.0f) {
        flying_ = false;
        landing_ = false;
      }
    } else {
      z_ += target_z_ > z_ ? dz : -dz;
    }
  }
}

Status SimDrone::Connect() {
  if (!link_up_) return Status::IoError("sim: link down");
  std::lock_guard<std::mutex> lock(mutex_);
  connected_ = true;
  return Status::Ok();
}

StatusOr<PreflightInfo> SimDrone::Preflight() {
  if (!link_up_ || !connected_) return Status::FailedPrecondition("sim: not connected");
  PreflightInfo info;
  info.multiranger_deck = config_.multiranger_deck;
  info.flow_deck = config_.flow_deck;
  info.battery_v = config_.battery_v;
  return info;
}

Status SimDrone::TakeOff(float height_m, float duration_s) {
  if (!std::isfinite(height_m) || height_m <= 0.0f || height_m > 3.0f)
    return Status::InvalidArgument("height_m", "must be in (0, 3]");
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!connected_ || !link_up_) return Status::FailedPrecondition("sim: not connected");
    AdvanceLocked(SimNow());
    if (crashed_) return Status::FailedPrecondition("sim: the drone has crashed");
    flying_ = true;
    landing_ = false;
    target_z_ = height_m;
    z_rate_mps_ = height_m / std::max(0.1f, duration_s);
    last_setpoint_s_ = sim_s_;  // take-off counts as a setpoint for the watchdog
    cmd_vx_ = cmd_vy_ = 0.0f;
  }
  SleepSim(std::max(0.1f, duration_s));
  std::lock_guard<std::mutex> lock(mutex_);
  AdvanceLocked(SimNow());
  last_setpoint_s_ = sim_s_;
  if (!flying_) return Status::Internal("sim: take-off failed");
  return Status::Ok();
}

StatusOr<DroneState> SimDrone::Observe() {
  if (!link_up_) return Status::IoError("sim: link lost");
  std::lock_guard<std::mutex> lock(mutex_);
  AdvanceLocked(SimNow());
  DroneState s = last_sensed_;
  const float dt_since = static_cast<float>(sim_s_ - s.time_s);
  s.time_s = sim_s_;
  s.z_m = z_;
  s.flying = flying_;
  s.crashed = crashed_;
  if (position_frozen_) {
    s.position_age_s += dt_since;
  } else {
    const float sd = config_.position_noise_sd_m;
    s.x_m = x_ + sd * static_cast<float>(rng_.Normal());
    s.y_m = y_ + sd * static_cast<float>(rng_.Normal());
    s.vx_mps = vx_;
    s.vy_mps = vy_;
    s.position_age_s = 0.0f;
  }
  const std::array<float, 4> exact = engine::CastLasers(world_, {x_, y_}, config_.laser_range_m);
  for (int i = 0; i < 4; ++i) {
    if (ranges_frozen_ || rng_.Uniform01f() < config_.range_dropout_prob) {
      s.range_age_s[i] += dt_since;  // the last reading stays, getting older
      continue;
    }
    const float r = exact[i] + config_.range_noise_sd_m * static_cast<float>(rng_.Normal());
    s.range_m[i] =
        r >= config_.laser_range_m ? std::numeric_limits<float>::quiet_NaN() : std::max(0.0f, r);
    s.range_age_s[i] = 0.0f;
  }
  last_sensed_ = s;
  return s;
}

Status SimDrone::CommandVelocity(float vx_mps, float vy_mps) {
  if (!link_up_) return Status::IoError("sim: link lost");
  if (!std::isfinite(vx_mps) || !std::isfinite(vy_mps))
    return Status::InvalidArgument("velocity", "must be finite");
  std::lock_guard<std::mutex> lock(mutex_);
  AdvanceLocked(SimNow());
  pending_.push_back({sim_s_ + static_cast<double>(config_.command_latency_s), vx_mps, vy_mps});
  ++commands_received_;
  return Status::Ok();
}

Status SimDrone::Land(float duration_s) {
  if (!link_up_) return Status::IoError("sim: link lost");
  float height = 0.0f;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    AdvanceLocked(SimNow());
    ++commands_received_;
    if (!flying_) return Status::Ok();
    landing_ = true;
    target_z_ = 0.0f;
    height = z_;
    z_rate_mps_ = std::max(0.05f, height / std::max(0.1f, duration_s));
    last_setpoint_s_ = sim_s_;
  }
  // Poll until down: the watchdog must not cut the motors during a slow descent.
  for (int i = 0; i < 1000; ++i) {
    SleepSim(0.05);
    std::lock_guard<std::mutex> lock(mutex_);
    AdvanceLocked(SimNow());
    last_setpoint_s_ = sim_s_;
    if (!flying_) return Status::Ok();
  }
  return Status::Internal("sim: landing did not finish");
}

void SimDrone::EmergencyStop() {
  std::lock_guard<std::mutex> lock(mutex_);
  AdvanceLocked(SimNow());
  emergency_stopped_ = true;
  flying_ = false;
  landing_ = false;
  z_ = 0.0f;
  vx_ = vy_ = 0.0f;
}

LinkStatus SimDrone::link() const {
  LinkStatus s;
  s.connected = connected_ && link_up_;
  s.quality = link_up_ ? 1.0f : 0.0f;
  s.battery_v = config_.battery_v;
  return s;
}

void SimDrone::Disconnect() {
  std::lock_guard<std::mutex> lock(mutex_);
  connected_ = false;
}

DroneState SimDrone::Truth() {
  std::lock_guard<std::mutex> lock(mutex_);
  AdvanceLocked(SimNow());
  DroneState s;
  s.time_s = sim_s_;
  s.x_m = x_;
  s.y_m = y_;
  s.z_m = z_;
  s.vx_mps = vx_;
  s.vy_mps = vy_;
  s.flying = flying_;
  s.crashed = crashed_;
  return s;
}

}  // namespace hw
