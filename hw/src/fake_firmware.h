// FakeFirmware: the firmware side of CRTP for the emulator, without sockets: packets in,
// packets out, and a Step() that advances the flight model and emits due log blocks. It answers
// what cflib's connection asks, in its order: link service source ("Bitcraze Crazyflie"),
// protocol version, log reset and TOC, the memory count, param TOC and values; then commanders,
// localization (an external position moves the estimate into the mocap's frame, as the Kalman
// filter does) and the supervisor (fake_supervisor.h). The FakeCrazyflie wraps it with a UDP
// socket and a thread. Not thread-safe.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "engine/env/world.h"
#include "fake_flight.h"
#include "fake_supervisor.h"
#include "hw/crtp.h"
#include "hw/crtp_localization.h"
#include "hw/crtp_log.h"
#include "hw/fake_crazyflie.h"

namespace hw {

class FakeFirmware {
 public:
  FakeFirmware(const engine::World& world, const FakeCrazyflieConfig& config, double now_s);
  FakeFirmware(const FakeFirmware&) = delete;
  FakeFirmware& operator=(const FakeFirmware&) = delete;

  // One packet from the client; replies are appended to *out.
  void Handle(const CrtpPacket& in, double now_s, std::vector<CrtpPacket>* out);
  // Advances the flight model to now_s and appends the log blocks that are due.
  void Step(double now_s, std::vector<CrtpPacket>* out);

  void set_stream_ranges(bool stream) { stream_ranges_ = stream; }
  void set_battery_v(float volts) { battery_v_ = volts; }
  void set_decks(bool multiranger, bool flow);
  FakeCrazyflieState state(double now_s) const;

 private:
  struct LogVar {
    std::string group, name;
    LogType type;
    std::function<double()> read;
    bool is_range = false;
  };
  struct ParamVar {
    std::string group, name;
    uint8_t type_byte;
    double value;
    double default_value = 0.0;  // set by BuildTocs to the boot value
  };
  struct Block {
    uint8_t id = 0;
    std::vector<LogVariable> vars;
    int period_ms = 0;
    double next_s = 0.0;
    bool running = false;
  };
  void BuildTocs();
  void HandleLogToc(const CrtpPacket& in, std::vector<CrtpPacket>* out);
  void HandleLogControl(const CrtpPacket& in, double now_s, std::vector<CrtpPacket>* out);
  void HandleLink(const CrtpPacket& in, std::vector<CrtpPacket>* out);
  void HandleMemory(const CrtpPacket& in, std::vector<CrtpPacket>* out);
  void HandleLocalization(const CrtpPacket& in);
  void HandleHighLevel(const CrtpPacket& in, double now_s, std::vector<CrtpPacket>* out);
  // fake_firmware_params.cc
  void HandleParam(const CrtpPacket& in, std::vector<CrtpPacket>* out);
  void HandleParamMisc(const CrtpPacket& in, std::vector<CrtpPacket>* out);
  void HandleParamWrite(ParamVar* p, double value);
  Block* FindBlock(uint8_t id);
  size_t BlockBytes(const std::vector<LogVariable>& vars) const;
  CrtpPacket BlockPacket(const Block& block, double now_s) const;
  ParamVar* FindParam(const std::string& group, const std::string& name);
  uint16_t RangeMm(int direction) const;  // 0..3 = +x, +y, -x, -y

  const engine::World world_;
  const FakeCrazyflieConfig config_;
  FakeFlight flight_;          // refers to world_ and config_
  FakeSupervisor supervisor_;  // refers to flight_
  double clock_s_;             // the last Step's time, for log variables that depend on it
  const double boot_s_;
  double last_step_s_;
  double last_rx_s_;
  float origin_x_m_, origin_y_m_;  // the estimator's origin in the world
  int estimator_resets_ = 0;
  int external_positions_ = 0;
  ExternalPosition last_external_;
  float battery_v_;
  bool stream_ranges_ = true;
  std::vector<LogVar> log_vars_;
  std::vector<ParamVar> params_;
  uint32_t log_crc_ = 0, param_crc_ = 0;
  std::vector<Block> blocks_;
  uint64_t packets_in_ = 0, packets_out_ = 0;
};

}  // namespace hw
