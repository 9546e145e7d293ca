// FakeCrazyflie: a CRTP peer that plays the firmware side over a real UDP socket, so the client
// code (codec, UDP link, connection, Crazyflie) and Bitcraze's cflib (tests/cflib) are tested
// byte for byte. It answers cflib's whole connection (link service, protocol version, log and
// param TOC (V2) with values, memory count), log block requests, streams log blocks at their
// period, has the supervisor (arming, emergency stop, state bitfield), takes external positions,
// flies a first-order model of velocity/hover setpoints and high-level take-off/land/go-to in an
// engine World (a swept touch of an obstacle is a crash), reads the Multi-ranger from that World
// (engine::CastLasers; out of range -> 32767, the firmware's "no reading"), and keeps the
// firmware's setpoint watchdog: no low-level setpoint for 500 ms -> level out (velocity decays to
// zero, height kept), 2 s -> motors off and locked. Like the firmware it deletes all log blocks
// when a block fires after 1 s without a packet from the client.
// Thread-safety: Start/Stop from one thread; knobs and state() from any thread.
#pragma once

#include <atomic>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "engine/env/world.h"
#include "engine/status.h"

namespace hw {

using engine::Status;

class FakeFirmware;

struct FakeCrazyflieConfig {
  std::string host = "127.0.0.1";  // bind address
  int udp_port = 0;                // 0 = any free port (see port())
  int protocol_version = 12;       // >= 9: setpoint ids 8/10; >= 12: supervisor on port 9
  float laser_range_m = 4.0f;      // Multi-ranger reach; beyond it reads 32767
  float velocity_tau_s = 0.1f;     // first-order response to velocity setpoints
  float drone_radius_m = 0.05f;
  float battery_v = 4.1f;
  bool multiranger_deck = true;
  bool flow_deck = true;
  bool auto_arm = true;  // a brushed Crazyflie 2.x arms itself; false: needs an arming request
  int tick_ms = 5;       // physics and log scheduling step
  float watchdog_level_out_s = 0.5f;
  float watchdog_off_s = 2.0f;
  Status Validate() const;
};

enum class FakeFlightMode {
  kIdle,       // motors off (on the ground, or falling)
  kHighLevel,  // flying a high-level plan (take-off, land, hold)
  kLowLevel,   // following generic setpoints
  kLevelOut,   // watchdog warning: no setpoint for > 500 ms
  kLocked,     // watchdog timeout or emergency: motors off until reboot
  kCrashed,    // touched an obstacle: motors off
};
const char* FakeFlightModeName(FakeFlightMode mode);

// The emulator's truth (world frame).
struct FakeCrazyflieState {
  float x_m = 0, y_m = 0, z_m = 0, vx_mps = 0, vy_mps = 0;
  FakeFlightMode mode = FakeFlightMode::kIdle;
  bool motors_on = false;
  bool flying = false;        // motors on and off the ground
  int setpoints = 0;          // low-level setpoints accepted
  double setpoint_age_s = 0;  // since the last accepted setpoint (+inf: none yet)
  int log_blocks = 0;         // existing log blocks
  int estimator_resets = 0;
  int external_positions = 0;                   // 6:0 packets received
  float ext_x_m = 0, ext_y_m = 0, ext_z_m = 0;  // the last one, in the estimate's frame
  uint64_t packets_in = 0, packets_out = 0;
};

class FakeCrazyflie {
 public:
  FakeCrazyflie(const engine::World& world, const FakeCrazyflieConfig& config);
  ~FakeCrazyflie();
  FakeCrazyflie(const FakeCrazyflie&) = delete;
  FakeCrazyflie& operator=(const FakeCrazyflie&) = delete;

  // Binds the socket and starts the thread. InvalidArgument for a bad config, IoError when
  // the port cannot be bound, FailedPrecondition when already started.
  Status Start();
  void Stop();                        // idempotent
  int port() const { return port_; }  // the bound port (after Start)
  std::string uri() const;            // "udp://HOST:PORT" for clients

  // Test knobs.
  void set_drop_all(bool drop);         // link loss: ignore every packet and send nothing
  void set_stream_ranges(bool stream);  // false: blocks with range.* stop arriving
  void set_battery_v(float volts);
  void set_decks(bool multiranger, bool flow);
  FakeCrazyflieState state() const;

 private:
  void Loop();

  std::unique_ptr<FakeFirmware> firmware_;  // GUARDED_BY(mutex_)
  const FakeCrazyflieConfig config_;
  mutable std::mutex mutex_;
  std::atomic<bool> running_{false};
  std::atomic<bool> drop_all_{false};
  int fd_ = -1;
  int port_ = 0;
  std::thread thread_;
};

}  // namespace hw
