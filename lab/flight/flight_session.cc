#include "lab/flight/flight_session.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <thread>

namespace flight {
namespace {

// `value` with `decimals` digits after the point.
std::string Fixed(double value, int decimals = 2) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, value);
  return buf;
}

const char* kBeamNames[4] = {"+x", "+y", "-x", "-y"};

}  // namespace

const char* FlightStateName(FlightState state) {
  switch (state) {
    case FlightState::kConnecting:
      return "connecting";
    case FlightState::kPreflight:
      return "preflight";
    case FlightState::kTakeoff:
      return "takeoff";
    case FlightState::kFlying:
      return "flying";
    case FlightState::kLanding:
      return "landing";
    case FlightState::kLanded:
      return "landed";
    case FlightState::kStopped:
      return "stopped";
  }
  return "stopped";
}

const char* FlightOutcomeName(FlightOutcome outcome) {
  switch (outcome) {
    case FlightOutcome::kReached:
      return "reached";
    case FlightOutcome::kLanded:
      return "landed";
    case FlightOutcome::kCollision:
      return "collision";
    case FlightOutcome::kTimeout:
      return "timeout";
    case FlightOutcome::kAborted:
      return "aborted";
  }
  return "aborted";
}

bool ParseFlightOp(const std::string& name, FlightOp* op) {
  static const std::pair<const char*, FlightOp> kOps[] = {{"land", FlightOp::kLand},
                                                          {"estop", FlightOp::kEstop},
                                                          {"set_alpha", FlightOp::kSetAlpha},
                                                          {"set_eta", FlightOp::kSetEta},
                                                          {"resume_art", FlightOp::kResumeArt},
                                                          {"keepalive", FlightOp::kKeepalive}};
  for (const auto& [n, o] : kOps) {
    if (name == n) {
      *op = o;
      return true;
    }
  }
  return false;
}

FlightSession::FlightSession(hw::Drone* drone, Policy policy, engine::Pilot* pilot,
                             const engine::World& world, const FlightConfig& config,
                             FlightObserver* observer, hw::Clock* clock)
    : drone_(drone),
      policy_(std::move(policy)),
      pilot_(pilot),
      world_(world),
      config_(config),
      observer_(observer),
      clock_(clock) {}

void FlightSession::SetState(FlightState state, const std::string& reason) {
  observer_->OnState(state, reason);
}

void FlightSession::TripOnce(FlightOutcome outcome, const std::string& reason, bool land) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (trip_.tripped) return;  // the first cause is the one that counts
  trip_.tripped = true;
  trip_.outcome = outcome;
  trip_.reason = reason;
  trip_.land = land;
  trip_.detected_s = clock_->Now();
}

void FlightSession::Post(FlightOp op, float value) {
  if (op == FlightOp::kEstop) {
    // No queueing: the motors stop on this thread, whatever the control loop is doing.
    TripOnce(FlightOutcome::kAborted, "emergency stop by the operator", /*land=*/false);
    drone_->EmergencyStop();
    double expected = 0.0;
    safe_command_s_.compare_exchange_strong(expected, clock_->Now());
    estopped_ = true;
    return;
  }
  if (op == FlightOp::kKeepalive) {
    last_keepalive_s_ = clock_->Now();
    return;
  }
  std::lock_guard<std::mutex> lock(mutex_);
  commands_.emplace_back(op, value);
}

void FlightSession::ApplyCommands() {
  std::vector<std::pair<FlightOp, float>> commands;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    commands.swap(commands_);
  }
  for (const auto& [op, value] : commands) {
    switch (op) {
      case FlightOp::kLand:
        TripOnce(FlightOutcome::kLanded, "land requested", /*land=*/true);
        break;
      case FlightOp::kControllerLost:
        TripOnce(FlightOutcome::kAborted, "the controlling process is gone", /*land=*/true);
        break;
      case FlightOp::kSetAlpha:
        if (pilot_ && pilot_->is_iqn()) pilot_->set_fixed_alpha(value);
        break;
      case FlightOp::kSetEta:
        if (pilot_ && pilot_->is_iqn()) pilot_->set_eta(value);
        break;
      case FlightOp::kResumeArt:
        if (pilot_ && pilot_->is_iqn()) pilot_->set_adaptive(true);
        break;
      case FlightOp::kEstop:
      case FlightOp::kKeepalive:
        break;  // handled in Post
    }
  }
  if (config_.limits.lease_s > 0 &&
      clock_->Now() - last_keepalive_s_.load() > static_cast<double>(config_.limits.lease_s)) {
    TripOnce(FlightOutcome::kAborted,
             "the controlling client sent no keepalive for " +
                 Fixed(static_cast<double>(config_.limits.lease_s)) + " s",
             /*land=*/true);
  }
}

// False (and a trip) when the state is unsafe to fly on.
bool FlightSession::CheckState(const hw::DroneState& s, int step) {
  const FlightLimits& lim = config_.limits;
  if (s.crashed) {
    TripOnce(FlightOutcome::kCollision, "the drone hit an obstacle", /*land=*/false);
    return false;
  }
  if (!s.flying) {
    TripOnce(FlightOutcome::kAborted, "the drone stopped flying on its own", /*land=*/false);
    return false;
  }
  if (!std::isfinite(s.x_m) || !std::isfinite(s.y_m)) {
    TripOnce(FlightOutcome::kAborted, "non-finite position estimate", /*land=*/true);
    return false;
  }
  if (!(s.position_age_s <= lim.max_sensor_age_s)) {
    TripOnce(FlightOutcome::kAborted,
             "stale position estimate (" + Fixed(static_cast<double>(s.position_age_s)) + " s old)",
             /*land=*/true);
    return false;
  }
  for (int i = 0; i < 4; ++i) {
    if (!(s.range_age_s[i] <= lim.max_sensor_age_s)) {
      TripOnce(FlightOutcome::kAborted,
               std::string("stale or missing range ") + kBeamNames[i] + " (" +
                   Fixed(static_cast<double>(s.range_age_s[i])) + " s old)",
               /*land=*/true);
      return false;
    }
  }
  const float fence = world_.arena_half_width_m - lim.geofence_margin_m;
  if (std::abs(s.x_m) > fence || std::abs(s.y_m) > fence) {
    TripOnce(FlightOutcome::kAborted,
             "geofence breach at x=" + Fixed(static_cast<double>(s.x_m)) +
                 " y=" + Fixed(static_cast<double>(s.y_m)) + " m",
             /*land=*/true);
    return false;
  }
  const hw::LinkStatus link = drone_->link();
  if (!link.connected) {
    TripOnce(FlightOutcome::kAborted, "link lost", /*land=*/true);
    return false;
  }
  if (link.battery_v >= 0.0f && link.battery_v < lim.min_battery_v) {
    TripOnce(FlightOutcome::kAborted,
             "battery low (" + Fixed(static_cast<double>(link.battery_v)) + " V)", /*land=*/true);
    return false;
  }
  if (std::hypot(s.x_m - world_.goal.x, s.y_m - world_.goal.y) < config_.goal_radius_m) {
    TripOnce(FlightOutcome::kReached, "goal reached", /*land=*/true);
    return false;
  }
  if (step >= lim.max_steps) {
    TripOnce(FlightOutcome::kTimeout, "no goal after " + std::to_string(step) + " steps",
             /*land=*/true);
    return false;
  }
  return true;
}

void FlightSession::Watchdog() {
  // Drone time runs time_scale times faster in a sped-up simulation, compute does not: the
  // limit shrinks with the scale but never below 100 ms on the clock (wall-clock time in a real
  // flight).
  const double stall_s =
      std::max(0.1, static_cast<double>(config_.limits.stall_s) / config_.time_scale);
  while (!finished_) {
    clock_->SleepFor(0.01);
    if (!armed_) continue;
    const double quiet = clock_->Now() - last_tick_s_.load();
    if (quiet > stall_s) {
      // The loop cannot land the drone while it is stuck: cut the motors from here.
      TripOnce(FlightOutcome::kAborted, "control loop stalled for " + Fixed(quiet) + " s",
               /*land=*/false);
      drone_->EmergencyStop();
      double expected = 0.0;
      safe_command_s_.compare_exchange_strong(expected, clock_->Now());
      estopped_ = true;
      armed_ = false;
      return;
    }
  }
}

void FlightSession::SafeStop(FlightResult* result) {
  Trip trip;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    trip = trip_;
  }
  auto mark_safe = [this] {
    double expected = 0.0;
    safe_command_s_.compare_exchange_strong(expected, clock_->Now());
  };
  if (!estopped_) {
    if (trip.land) {
      (void)drone_->CommandVelocity(0.0f, 0.0f);  // hover first: the fastest safe command
      mark_safe();
      SetState(FlightState::kLanding, trip.reason);
      const hw::Status landed = drone_->Land(config_.land_s);
      if (landed.ok() && !estopped_) {
        result->final_state = FlightState::kLanded;
      } else {
        drone_->EmergencyStop();  // landing is impossible (dead link, ...): motors off
        result->final_state = FlightState::kStopped;
        if (!landed.ok()) trip.reason += "; landing failed (" + landed.ToString() + ")";
      }
    } else {
      drone_->EmergencyStop();
      mark_safe();
      result->final_state = FlightState::kStopped;
    }
  } else {
    result->final_state = FlightState::kStopped;
  }
  result->outcome = trip.outcome;
  result->reason = trip.reason;
  if (safe_command_s_.load() > 0.0)
    result->safe_command_latency_ms = (safe_command_s_.load() - trip.detected_s) * 1e3;
  SetState(result->final_state, trip.reason);
}

std::string FlightSession::Prepare() {
  SetState(FlightState::kConnecting);
  const hw::Status connected = drone_->Connect();
  if (!connected.ok()) return "connect: " + connected.ToString();

  SetState(FlightState::kPreflight);
  const hw::StatusOr<hw::PreflightInfo> pre = drone_->Preflight();
  if (!pre.ok()) return "pre-flight: " + pre.status().ToString();
  if (config_.require_decks && !pre->multiranger_deck) {
    return "pre-flight: no Multi-ranger deck detected";
  }
  if (config_.require_decks && !pre->flow_deck) return "pre-flight: no Flow deck detected";
  if (pre->battery_v >= 0.0f && pre->battery_v < config_.limits.min_battery_v) {
    return "pre-flight: battery " + Fixed(static_cast<double>(pre->battery_v)) +
           " V is below the " + Fixed(static_cast<double>(config_.limits.min_battery_v)) +
           " V limit";
  }
  if (!drone_->link().connected) return "pre-flight: link down";
  const hw::StatusOr<hw::DroneState> s = drone_->Observe();
  if (!s.ok()) return "pre-flight: no state from the drone: " + s.status().ToString();
  // One decision on the ground warms caches and buffers, so the first airborne step is not
  // judged an overrun for costs that only the first call pays; then ART starts afresh.
  engine::Observation obs{};
  obs[0] = s->x_m;
  obs[1] = s->y_m;
  obs[2] = std::hypot(s->x_m - world_.goal.x, s->y_m - world_.goal.y);
  for (int i = 3; i < 7; ++i) obs[i] = config_.laser_range_m;
  const engine::Decision& warm = policy_(obs);
  if (!warm.finite) return "pre-flight: the policy produced a non-finite value";
  if (pilot_) pilot_->ResetEpisode();
  return "";
}

bool FlightSession::ControlStep(int step, double* t0_drone_s, FlightFrame* frame,
                                FlightResult* result) {
  ApplyCommands();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (trip_.tripped) return false;
  }
  const hw::StatusOr<hw::DroneState> observed = drone_->Observe();
  if (!observed.ok()) {
    TripOnce(FlightOutcome::kAborted, "link lost: " + observed.status().ToString(), true);
    return false;
  }
  const hw::DroneState& s = *observed;
  if (*t0_drone_s < 0) *t0_drone_s = s.time_s;
  if (!CheckState(s, step)) {
    result->flight_time_s = s.time_s - *t0_drone_s;
    return false;
  }
  engine::Observation obs;
  obs[0] = s.x_m;
  obs[1] = s.y_m;
  obs[2] = std::hypot(s.x_m - world_.goal.x, s.y_m - world_.goal.y);
  for (int i = 0; i < 4; ++i) {
    // A fresh "no reading" means nothing within range: what the policy saw in training.
    const float r = std::isfinite(s.range_m[i]) ? s.range_m[i] : config_.laser_range_m;
    frame->lasers_m[i] = std::clamp(r, 0.0f, config_.laser_range_m);
    obs[3 + i] = frame->lasers_m[i];
  }
  const double decide_start = clock_->Now();
  const engine::Decision& d = policy_(obs);
  const double decide_s = clock_->Now() - decide_start;
  if (!d.finite || !std::isfinite(d.velocity_mps.x) || !std::isfinite(d.velocity_mps.y)) {
    TripOnce(FlightOutcome::kAborted, "the policy produced a non-finite value", true);
    return false;
  }
  if (decide_s > static_cast<double>(config_.limits.max_decide_s)) {
    TripOnce(FlightOutcome::kAborted,
             "policy step overran: " + Fixed(decide_s * 1e3, 1) + " ms > " +
                 Fixed(static_cast<double>(config_.limits.max_decide_s) * 1e3, 1) + " ms",
             true);
    return false;
  }
  const hw::Status sent = drone_->CommandVelocity(d.velocity_mps.x, d.velocity_mps.y);
  if (!sent.ok()) {
    TripOnce(FlightOutcome::kAborted, "link lost: " + sent.ToString(), true);
    return false;
  }
  frame->step = step;
  frame->t_s = s.time_s - *t0_drone_s;
  frame->state = s;
  frame->decision = d;
  frame->cmd_vx_mps = d.velocity_mps.x;
  frame->cmd_vy_mps = d.velocity_mps.y;
  frame->link = drone_->link();
  frame->decide_ms = static_cast<float>(decide_s * 1e3);
  observer_->OnFrame(*frame);
  result->flight_time_s = frame->t_s;
  return true;
}

FlightResult FlightSession::Run() {
  // This thread sleeps on the clock (take-off, ticks, landing) while the watchdog does too.
  hw::ClockParticipation control_thread(clock_);
  FlightResult result;
  auto fail = [&](const std::string& reason) {
    result.outcome = FlightOutcome::kAborted;
    result.final_state = FlightState::kStopped;
    result.reason = reason;
    SetState(FlightState::kStopped, reason);
    return result;
  };
  if (const std::string not_ready = Prepare(); !not_ready.empty()) return fail(not_ready);

  SetState(FlightState::kTakeoff);
  const hw::Status up = drone_->TakeOff(config_.height_m, config_.takeoff_s);
  if (!up.ok()) {
    drone_->EmergencyStop();
    return fail("take-off: " + up.ToString());
  }

  SetState(FlightState::kFlying);
  last_keepalive_s_ = clock_->Now();  // the lease runs while airborne under our control
  clock_->AddParticipant();           // the watchdog's, counted before it can first sleep
  std::thread watchdog([this] {
    Watchdog();
    clock_->RemoveParticipant();
  });
  const double period_s = static_cast<double>(config_.limits.control_period_s) / config_.time_scale;
  double next_tick = clock_->Now();
  last_tick_s_ = next_tick;
  armed_ = true;
  double t0_drone_s = -1.0;
  FlightFrame frame;
  int step = 0;
  for (; ControlStep(step, &t0_drone_s, &frame, &result); ++step) {
    last_tick_s_ = clock_->Now();
    next_tick += period_s;
    // A late tick starts the schedule afresh rather than firing a burst to catch up.
    if (next_tick < clock_->Now()) next_tick = clock_->Now();
    clock_->SleepUntil(next_tick);
  }
  armed_ = false;
  result.steps = step;
  SafeStop(&result);
  finished_ = true;
  control_thread.Leave();  // the watchdog's last sleep must end for the join to return
  watchdog.join();
  return result;
}

}  // namespace flight
