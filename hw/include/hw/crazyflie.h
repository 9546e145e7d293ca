// Crazyflie: the Drone interface for a real (radio://) or simulated (udp://) Crazyflie 2.x over
// CRTP. Position and velocity come from the firmware's state estimate (stateEstimate.*, shifted
// by the configured origin into the world frame), ranges from the Multi-ranger deck (range.*, mm
// as uint16). Take-off and landing use the high-level commander; velocity commands are
// low-level hover setpoints at the take-off height (or world-velocity setpoints), resent by the
// connection's I/O thread so the firmware watchdog stays quiet while the caller commands.
// The drone must face world +x at the estimator reset (take-off turns it to yaw 0).
// Thread-safety: as Drone; EmergencyStop() and link() from any thread, the rest from one.
#pragma once

#include <atomic>
#include <memory>
#include <mutex>
#include <string>

#include "hw/connection.h"
#include "hw/drone.h"
#include "hw/link.h"

namespace hw {

enum class VelocitySetpointMode {
  kHover,          // generic hover setpoint: body-frame vx, vy (rotated by the estimated yaw), z
  kVelocityWorld,  // generic world-velocity setpoint; height held here with a P controller on z
};

struct CrazyflieConfig {
  ConnectionConfig connection;
  VelocitySetpointMode setpoint_mode = VelocitySetpointMode::kHover;
  // World position of the state estimate's origin (where the drone stood at the estimator
  // reset; the engine's start point for a flow-deck flight).
  float origin_x_m = 0.0f, origin_y_m = 0.0f;
  bool reset_estimator = true;     // kalman.resetEstimation 1 -> 0 before take-off (as cflib)
  int estimator_settle_ms = 2000;  // wait after the reset (cflib: 2 s)
  int state_period_ms = 50;        // log period of stateEstimate.*
  int range_period_ms = 100;       // range.* (the Multi-ranger updates every 100 ms)
  int battery_period_ms = 500;     // pm.vbat
  // Raw readings at or above this are "no reading" (cflib's Multiranger rule; a rejected
  // measurement reads 32767).
  int range_invalid_mm = 8000;
  float takeoff_tolerance_m = 0.1f;  // TakeOff is done within this of the height
  float landed_height_m = 0.08f;     // Land is done below this
  float settle_margin_s = 2.0f;      // TakeOff/Land wait duration_s + this at most
  // A velocity command is resent for this long; then the drone hovers in place until the next
  // command (a stalled caller never flies on at its last velocity).
  int command_hold_ms = 400;
  float height_gain_per_s = 1.5f;  // kVelocityWorld: vz = gain * (height - z), clamped
  float max_vz_mps = 0.3f;
  Status Validate() const;  // InvalidArgument naming the field
};

class Crazyflie : public Drone {
 public:
  // Takes an open link; nothing is sent before Connect().
  Crazyflie(std::unique_ptr<Link> link, const CrazyflieConfig& config);
  ~Crazyflie() override;

  std::string Describe() const override;
  // Connection set-up (version, TOCs, log blocks). IoError when the drone does not answer,
  // NotFound when a log variable is missing, FailedPrecondition when already connected.
  Status Connect() override;
  // deck.bcMultiranger, deck.bcFlow2 (or deck.bcFlow), and the battery voltage (waits up to one
  // battery period for a first sample). A deck param the firmware lacks reads as absent.
  StatusOr<PreflightInfo> Preflight() override;
  Status TakeOff(float height_m, float duration_s) override;
  StatusOr<DroneState> Observe() override;
  // FailedPrecondition when not flying, IoError when the link is not ready, InvalidArgument
  // for non-finite values.
  Status CommandVelocity(float vx_mps, float vy_mps) override;
  // High-level land from the current position, then a high-level stop (motors off) once the
  // estimate shows it down. IoError when that is not confirmed in duration_s + settle margin;
  // the motors are then left to the caller (still flying as far as this object knows).
  Status Land(float duration_s) override;
  void EmergencyStop() override;
  LinkStatus link() const override;
  // Stops resending setpoints, sends notify-setpoints-stop and a stop setpoint (motors off: a
  // drone still flying drops), then closes the link. Land() first.
  void Disconnect() override;

  // Motion capture: the drone's world position for the firmware's Kalman filter (6:0), shifted
  // into the estimate's frame by the origin. Stream it at the mocap rate. IoError when the link
  // is not ready.
  Status SendExternalPosition(float x_m, float y_m, float z_m);

  ConnectionStatus connection_status() const { return connection_.status(); }
  int protocol_version() const { return connection_.protocol_version(); }

 private:
  struct Estimate {
    float x_m = 0, y_m = 0, z_m = 0, vx_mps = 0, vy_mps = 0, yaw_deg = 0;
    double rx_s = -1.0;  // steady clock; < 0 never
  };
  void OnState(const LogSample& s);
  void OnRanges(const LogSample& s);
  void OnBattery(const LogSample& s);
  Estimate estimate() const;
  // Waits until pred(estimate) holds or the deadline passes; false on timeout.
  template <class Pred>
  bool WaitFor(Pred pred, double timeout_s) const;
  CrtpPacket HoverHere() const;  // zero-velocity setpoint at the held height

  const CrazyflieConfig config_;
  Connection connection_;
  double connect_s_ = 0.0;  // steady clock at Connect()
  bool blocks_declared_ = false;
  std::atomic<bool> flying_{false};
  std::atomic<float> hold_z_m_{0.0f};  // take-off height

  mutable std::mutex mutex_;        // the fields below, written by log callbacks on the I/O thread
  Estimate estimate_;               // GUARDED_BY(mutex_)
  std::array<float, 4> range_m_{};  // GUARDED_BY(mutex_): +x, +y, -x, -y
  double range_rx_s_ = -1.0;        // GUARDED_BY(mutex_)
  float battery_v_ = -1.0f;         // GUARDED_BY(mutex_)
};

// Opens the link of `uri` (udp://HOST:PORT or radio://N/CH/RATE/ADDR) and returns a Crazyflie
// ready to Connect(). InvalidArgument for a bad URI or config, NotFound when no Crazyradio is
// plugged in, IoError when the socket or dongle cannot be opened.
StatusOr<std::unique_ptr<Drone>> OpenCrazyflie(const std::string& uri,
                                               const CrazyflieConfig& config = {});

}  // namespace hw
