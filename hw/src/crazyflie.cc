#include "hw/crazyflie.h"

#include <chrono>
#include <cmath>
#include <limits>
#include <thread>

#include "hw/crtp_commander.h"
#include "hw/crtp_localization.h"

namespace hw {
namespace {

double NowS() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

void SleepMs(int ms) { std::this_thread::sleep_for(std::chrono::milliseconds(ms)); }

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kPi = 3.14159265358979f;

const std::vector<std::string> kStateVars = {"stateEstimate.x",  "stateEstimate.y",
                                             "stateEstimate.z",  "stateEstimate.vx",
                                             "stateEstimate.vy", "stateEstimate.yaw"};
// Front, left, back, right = +x, +y, -x, -y with the drone facing +x.
const std::vector<std::string> kRangeVars = {"range.front", "range.left", "range.back",
                                             "range.right"};
const std::vector<std::string> kBatteryVars = {"pm.vbat"};

}  // namespace

Status CrazyflieConfig::Validate() const {
  ENGINE_RETURN_IF_ERROR(connection.Validate());
  auto finite = [](float v) { return std::isfinite(v); };
  if (!finite(origin_x_m) || !finite(origin_y_m)) {
    return Status::InvalidArgument("origin_x_m", "must be finite");
  }
  if (estimator_settle_ms < 0 || estimator_settle_ms > 10000) {
    return Status::InvalidArgument("estimator_settle_ms", "must be in 0..10000");
  }
  for (auto [v, name] : {std::pair<int, const char*>{state_period_ms, "state_period_ms"},
                         {range_period_ms, "range_period_ms"},
                         {battery_period_ms, "battery_period_ms"}}) {
    if (v < 10 || v > 2540) return Status::InvalidArgument(name, "must be in 10..2540");
  }
  if (range_invalid_mm < 100 || range_invalid_mm > 65535) {
    return Status::InvalidArgument("range_invalid_mm", "must be in 100..65535");
  }
  if (!finite(takeoff_tolerance_m) || takeoff_tolerance_m <= 0.0f || takeoff_tolerance_m > 0.5f) {
    return Status::InvalidArgument("takeoff_tolerance_m", "must be in (0, 0.5]");
  }
  if (!finite(landed_height_m) || landed_height_m <= 0.0f || landed_height_m > 0.5f) {
    return Status::InvalidArgument("landed_height_m", "must be in (0, 0.5]");
  }
  if (!finite(settle_margin_s) || settle_margin_s < 0.0f || settle_margin_s > 30.0f) {
    return Status::InvalidArgument("settle_margin_s", "must be in [0, 30]");
  }
  // Longer than the firmware's 500 ms level-out would defeat the point of holding at all.
  if (command_hold_ms < 50 || command_hold_ms > 1000) {
    return Status::InvalidArgument("command_hold_ms", "must be in 50..1000");
  }
  if (!finite(height_gain_per_s) || height_gain_per_s < 0.0f || height_gain_per_s > 10.0f) {
    return Status::InvalidArgument("height_gain_per_s", "must be in [0, 10]");
  }
  if (!finite(max_vz_mps) || max_vz_mps < 0.0f || max_vz_mps > 2.0f) {
    return Status::InvalidArgument("max_vz_mps", "must be in [0, 2]");
  }
  return Status::Ok();
}

Crazyflie::Crazyflie(std::unique_ptr<Link> link, const CrazyflieConfig& config)
    : config_(config), connection_(std::move(link), config.connection) {
  range_m_.fill(std::numeric_limits<float>::quiet_NaN());
}

Crazyflie::~Crazyflie() { Crazyflie::Disconnect(); }  // this class's, not an override's

std::string Crazyflie::Describe() const { return connection_.uri(); }

Status Crazyflie::Connect() {
  ENGINE_RETURN_IF_ERROR(config_.Validate());
  if (connection_.state() != ConnectionState::kDisconnected) {
    return Status::FailedPrecondition("already connected to " + Describe());
  }
  // Blocks are declared once; a second Connect() (after a failed one) reuses them.
  if (!blocks_declared_) {
    StatusOr<int> b = connection_.AddLogBlock(kStateVars, config_.state_period_ms,
                                              [this](const LogSample& s) { OnState(s); });
    if (b.ok()) {
      b = connection_.AddLogBlock(kRangeVars, config_.range_period_ms,
                                  [this](const LogSample& s) { OnRanges(s); });
    }
    if (b.ok()) {
      b = connection_.AddLogBlock(kBatteryVars, config_.battery_period_ms,
                                  [this](const LogSample& s) { OnBattery(s); });
    }
    if (!b.ok()) return b.status();
    blocks_declared_ = true;
  }
  connect_s_ = NowS();
  return connection_.Connect();
}

void Crazyflie::OnState(const LogSample& s) {
  std::lock_guard<std::mutex> lock(mutex_);
  estimate_.x_m = static_cast<float>(s.values[0]);
  estimate_.y_m = static_cast<float>(s.values[1]);
  estimate_.z_m = static_cast<float>(s.values[2]);
  estimate_.vx_mps = static_cast<float>(s.values[3]);
  estimate_.vy_mps = static_cast<float>(s.values[4]);
  estimate_.yaw_deg = static_cast<float>(s.values[5]);
  estimate_.rx_s = s.rx_time_s;
}

void Crazyflie::OnRanges(const LogSample& s) {
  std::lock_guard<std::mutex> lock(mutex_);
  for (size_t i = 0; i < 4; ++i) {
    const double mm = s.values[i];
    range_m_[i] = mm >= config_.range_invalid_mm ? std::numeric_limits<float>::quiet_NaN()
                                                 : static_cast<float>(mm / 1000.0);
  }
  range_rx_s_ = s.rx_time_s;
}

void Crazyflie::OnBattery(const LogSample& s) {
  std::lock_guard<std::mutex> lock(mutex_);
  battery_v_ = static_cast<float>(s.values[0]);
}

Crazyflie::Estimate Crazyflie::estimate() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return estimate_;
}

template <class Pred>
bool Crazyflie::WaitFor(Pred pred, double timeout_s) const {
  const double deadline_s = NowS() + timeout_s;
  while (true) {
    if (pred(estimate())) return true;
    if (NowS() >= deadline_s) return false;
    SleepMs(10);
  }
}

StatusOr<PreflightInfo> Crazyflie::Preflight() {
  if (connection_.state() != ConnectionState::kReady) {
    return Status::FailedPrecondition(std::string("pre-flight needs a ready link (") +
                                      ConnectionStateName(connection_.state()) + ")");
  }
  auto deck = [this](const char* name) -> StatusOr<bool> {
    StatusOr<double> v = connection_.ReadParam(name);
    if (!v.ok()) {
      if (v.status().code() == engine::StatusCode::kNotFound) return false;  // no such driver
      return v.status();
    }
    return *v != 0.0;
  };
  PreflightInfo info;
  StatusOr<bool> ranger = deck("deck.bcMultiranger");
  if (!ranger.ok()) return ranger.status();
  info.multiranger_deck = *ranger;
  StatusOr<bool> flow2 = deck("deck.bcFlow2");
  if (!flow2.ok()) return flow2.status();
  info.flow_deck = *flow2;
  if (!info.flow_deck) {
    StatusOr<bool> flow1 = deck("deck.bcFlow");
    if (!flow1.ok()) return flow1.status();
    info.flow_deck = *flow1;
  }
  const double deadline_s = NowS() + config_.battery_period_ms / 1000.0 + 0.5;
  while (true) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      info.battery_v = battery_v_;
    }
    if (info.battery_v >= 0.0f || NowS() >= deadline_s) break;
    SleepMs(10);
  }
  return info;
}

Status Crazyflie::TakeOff(float height_m, float duration_s) {
  if (!std::isfinite(height_m) || height_m < 0.1f || height_m > 3.0f) {
    return Status::InvalidArgument("height_m", "must be in [0.1, 3] m");
  }
  if (!std::isfinite(duration_s) || duration_s < 0.1f || duration_s > 30.0f) {
    return Status::InvalidArgument("duration_s", "must be in [0.1, 30] s");
  }
  if (connection_.state() != ConnectionState::kReady) {
    return Status::IoError(std::string("cannot take off: link ") +
                           ConnectionStateName(connection_.state()));
  }
  if (flying_.load()) return Status::FailedPrecondition("already flying");
  connection_.SetKeepAlive(std::nullopt);
  if (config_.reset_estimator) {
    ENGINE_RETURN_IF_ERROR(connection_.WriteParam("kalman.resetEstimation", 1));
    SleepMs(100);
    ENGINE_RETURN_IF_ERROR(connection_.WriteParam("kalman.resetEstimation", 0));
    SleepMs(config_.estimator_settle_ms);
  }
  // Whatever low-level setpoint came before must hand priority back, or the high-level
  // commander's plan is ignored.
  ENGINE_RETURN_IF_ERROR(connection_.Send(EncodeNotifySetpointsStop(0)));
  HlTakeOffLand cmd;
  cmd.height_m = height_m;
  cmd.yaw_rad = 0.0f;  // face +x, the world frame's forward
  cmd.use_current_yaw = false;
  cmd.duration_s = duration_s;
  const CrtpPacket request = EncodeHlTakeOff(cmd);
  StatusOr<CrtpPacket> reply = connection_.Request(
      request, [request](const CrtpPacket& p) { return IsHlReplyTo(p, request); });
  if (reply.ok() && HlReplyError(*reply) != kErrnoOk) {
    const uint8_t e = HlReplyError(*reply);
    return Status::FailedPrecondition(
        "the Crazyflie refused to take off: " +
        std::string(e == kErrnoBusy ? "EBUSY (the supervisor does not allow flight: locked, "
                                      "tumbled or not armed)"
                                    : "errno " + std::to_string(e)));
  }
  // No reply at all is tolerated (firmware that does not answer high-level commands); the
  // climb itself is the proof.
  flying_ = true;
  hold_z_m_ = height_m;
  const float target = height_m - config_.takeoff_tolerance_m;
  if (!WaitFor([target](const Estimate& e) { return e.rx_s >= 0 && e.z_m >= target; },
               static_cast<double>(duration_s + config_.settle_margin_s))) {
    return Status::IoError("take-off to " + std::to_string(height_m) + " m not reached within " +
                           std::to_string(duration_s + config_.settle_margin_s) +
                           " s (estimated z " + std::to_string(estimate().z_m) + " m)");
  }
  return Status::Ok();
}

StatusOr<DroneState> Crazyflie::Observe() {
  if (connection_.state() == ConnectionState::kDisconnected) {
    return Status::FailedPrecondition("not connected to " + Describe());
  }
  const double now_s = NowS();
  DroneState s;
  s.time_s = now_s - connect_s_;
  std::lock_guard<std::mutex> lock(mutex_);
  s.x_m = estimate_.x_m + config_.origin_x_m;
  s.y_m = estimate_.y_m + config_.origin_y_m;
  s.z_m = estimate_.z_m;
  s.vx_mps = estimate_.vx_mps;
  s.vy_mps = estimate_.vy_mps;
  s.position_age_s = estimate_.rx_s < 0 ? kInf : static_cast<float>(now_s - estimate_.rx_s);
  s.range_m = range_m_;
  s.range_age_s.fill(range_rx_s_ < 0 ? kInf : static_cast<float>(now_s - range_rx_s_));
  s.flying = flying_.load();
  return s;
}

CrtpPacket Crazyflie::HoverHere() const {
  const int version = connection_.protocol_version();
  if (config_.setpoint_mode == VelocitySetpointMode::kHover) {
    HoverSetpoint sp;
    sp.z_m = hold_z_m_.load();
    return EncodeHover(sp, version);
  }
  return EncodeVelocityWorld(VelocityWorldSetpoint{}, version);
}

Status Crazyflie::CommandVelocity(float vx_mps, float vy_mps) {
  if (!std::isfinite(vx_mps) || !std::isfinite(vy_mps)) {
    return Status::InvalidArgument("velocity", "must be finite");
  }
  if (!flying_.load()) return Status::FailedPrecondition("not flying: take off first");
  if (connection_.state() != ConnectionState::kReady) {
    return Status::IoError(std::string("link ") + ConnectionStateName(connection_.state()));
  }
  const Estimate e = estimate();
  const int version = connection_.protocol_version();
  CrtpPacket packet;
  if (config_.setpoint_mode == VelocitySetpointMode::kHover) {
    // The hover setpoint is body-frame: rotate the world velocity by -yaw.
    const float yaw = e.yaw_deg * kPi / 180.0f;
    HoverSetpoint sp;
    sp.vx_mps = std::cos(yaw) * vx_mps + std::sin(yaw) * vy_mps;
    sp.vy_mps = -std::sin(yaw) * vx_mps + std::cos(yaw) * vy_mps;
    sp.z_m = hold_z_m_.load();
    packet = EncodeHover(sp, version);
  } else {
    VelocityWorldSetpoint sp;
    sp.vx_mps = vx_mps;
    sp.vy_mps = vy_mps;
    const float vz = config_.height_gain_per_s * (hold_z_m_.load() - e.z_m);
    sp.vz_mps = std::fmax(-config_.max_vz_mps, std::fmin(config_.max_vz_mps, vz));
    packet = EncodeVelocityWorld(sp, version);
  }
  connection_.SetKeepAlive(packet, config_.command_hold_ms, HoverHere());
  return Status::Ok();
}

Status Crazyflie::Land(float duration_s) {
  if (!std::isfinite(duration_s) || duration_s < 0.1f || duration_s > 30.0f) {
    return Status::InvalidArgument("duration_s", "must be in [0.1, 30] s");
  }
  if (!flying_.load()) return Status::Ok();
  if (connection_.state() == ConnectionState::kDisconnected) {
    return Status::FailedPrecondition("not connected to " + Describe());
  }
  // Hand over from the low-level setpoints to the high-level commander's landing plan.
  connection_.SetKeepAlive(std::nullopt);
  (void)connection_.Send(EncodeNotifySetpointsStop(0));
  HlTakeOffLand cmd;
  cmd.height_m = 0.0f;
  cmd.use_current_yaw = true;  // no turning on the way down
  cmd.duration_s = duration_s;
  const CrtpPacket request = EncodeHlLand(cmd);
  StatusOr<CrtpPacket> reply = connection_.Request(
      request, [request](const CrtpPacket& p) { return IsHlReplyTo(p, request); });
  if (reply.ok() && HlReplyError(*reply) != kErrnoOk) {
    return Status::FailedPrecondition("the Crazyflie refused to land: errno " +
                                      std::to_string(HlReplyError(*reply)));
  }
  const float landed = config_.landed_height_m;
  const double start_s = NowS();
  const bool down =
      WaitFor([landed, start_s](const Estimate& e) { return e.rx_s > start_s && e.z_m <= landed; },
              static_cast<double>(duration_s + config_.settle_margin_s));
  if (!down) {
    // No motor stop on a guess: the drone may still be descending (or the link be gone while
    // its planner lands it). The caller decides: wait, or EmergencyStop().
    return Status::IoError("landing not confirmed within " +
                           std::to_string(duration_s + config_.settle_margin_s) +
                           " s (estimated z " + std::to_string(estimate().z_m) + " m)");
  }
  // Motors off at the end of the plan, as cflib does (land, wait, stop).
  (void)connection_.Send(EncodeHlStop(0));
  flying_ = false;
  return Status::Ok();
}

Status Crazyflie::SendExternalPosition(float x_m, float y_m, float z_m) {
  if (!std::isfinite(x_m) || !std::isfinite(y_m) || !std::isfinite(z_m)) {
    return Status::InvalidArgument("position", "must be finite");
  }
  if (connection_.state() != ConnectionState::kReady) {
    return Status::IoError(std::string("link ") + ConnectionStateName(connection_.state()));
  }
  return connection_.Send(
      EncodeExternalPosition({x_m - config_.origin_x_m, y_m - config_.origin_y_m, z_m}));
}

void Crazyflie::EmergencyStop() {
  const CrtpPacket stop = EncodeStopSetpoint();
  connection_.SendUrgent(stop);
  connection_.SetKeepAlive(stop);  // keep repeating it: one lost packet must not matter
  flying_ = false;
}

LinkStatus Crazyflie::link() const {
  const ConnectionStatus cs = connection_.status();
  LinkStatus s;
  s.connected = cs.state == ConnectionState::kReady;
  s.quality = cs.quality;
  s.last_rx_age_s = static_cast<float>(cs.last_rx_age_s);
  std::lock_guard<std::mutex> lock(mutex_);
  s.battery_v = battery_v_;
  return s;
}

void Crazyflie::Disconnect() {
  if (connection_.state() != ConnectionState::kDisconnected) {
    connection_.SetKeepAlive(std::nullopt);
    (void)connection_.Send(EncodeNotifySetpointsStop(0));
    (void)connection_.Send(EncodeStopSetpoint());
  }
  connection_.Close();  // flushes the two packets above first
  flying_ = false;
}

StatusOr<std::unique_ptr<Drone>> OpenCrazyflie(const std::string& uri,
                                               const CrazyflieConfig& config) {
  ENGINE_RETURN_IF_ERROR(config.Validate());
  StatusOr<std::unique_ptr<Link>> link = OpenLink(uri);
  if (!link.ok()) return link.status();
  return std::unique_ptr<Drone>(new Crazyflie(std::move(link).value(), config));
}

}  // namespace hw
