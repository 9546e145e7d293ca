#include "fake_firmware.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <optional>

#include "hw/crtp_commander.h"
#include "hw/crtp_localization.h"
#include "hw/crtp_param.h"
#include "hw/crtp_supervisor.h"
#include "hw/crtp_toc.h"

namespace hw {
namespace {

constexpr int kMaxLogVariables = 128;      // over all blocks
constexpr uint16_t kNoReadingMm = 32767;   // a measurement the Multi-ranger rejects
constexpr double kRadioTimeoutS = 1.0;     // CONFIG_RADIO_ACTIVITY_TIMEOUT_MS
constexpr uint16_t kRpytMinThrust = 1000;  // the firmware treats less as 0
// The link service source answers with this text (zero-padded to a full packet); cflib takes it
// as "this firmware has a protocol version" and asks for it next.
constexpr char kLinkSourceMagic[] = "Bitcraze Crazyflie";
constexpr uint8_t kMemoryInfoChannel = 0;
constexpr uint8_t kMemoryCmdCount = 0x01;    // [01] -> [01, count]
constexpr uint8_t kMemoryCmdDetails = 0x02;  // [02, id] -> [02, id, type, size u32, addr 8 B]

// FNV-1a over the TOC's names and types: stands in for the firmware's TOC CRC (an identity).
uint32_t Fnv(uint32_t h, const std::string& s) {
  for (char c : s) h = (h ^ static_cast<uint8_t>(c)) * 16777619u;
  return (h ^ 0u) * 16777619u;
}

}  // namespace

FakeFirmware::FakeFirmware(const engine::World& world, const FakeCrazyflieConfig& config,
                           double now_s)
    : world_(world),
      config_(config),
      flight_(world_, config_),
      supervisor_(&flight_, config.auto_arm),
      clock_s_(now_s),
      boot_s_(now_s),
      last_step_s_(now_s),
      last_rx_s_(now_s),
      origin_x_m_(world.start.x),
      origin_y_m_(world.start.y),
      battery_v_(config.battery_v) {
  BuildTocs();
}

void FakeFirmware::BuildTocs() {
  auto f = [this](std::string g, std::string n, LogType t, std::function<double()> read,
                  bool range = false) {
    log_vars_.push_back({std::move(g), std::move(n), t, std::move(read), range});
  };
  f("stateEstimate", "x", LogType::kFloat, [this] { return double(flight_.x() - origin_x_m_); });
  f("stateEstimate", "y", LogType::kFloat, [this] { return double(flight_.y() - origin_y_m_); });
  f("stateEstimate", "z", LogType::kFloat, [this] { return double(flight_.z()); });
  f("stateEstimate", "vx", LogType::kFloat, [this] { return double(flight_.vx()); });
  f("stateEstimate", "vy", LogType::kFloat, [this] { return double(flight_.vy()); });
  f("stateEstimate", "vz", LogType::kFloat, [this] { return double(flight_.vz()); });
  f("stateEstimate", "roll", LogType::kFloat, [] { return 0.0; });
  f("stateEstimate", "pitch", LogType::kFloat, [] { return 0.0; });
  f("stateEstimate", "yaw", LogType::kFloat, [this] { return double(flight_.yaw_deg()); });
  f(
      "range", "front", LogType::kUint16, [this] { return double(RangeMm(0)); }, true);
  f(
      "range", "back", LogType::kUint16, [this] { return double(RangeMm(2)); }, true);
  f(
      "range", "up", LogType::kUint16, [] { return double(kNoReadingMm); }, true);
  f(
      "range", "left", LogType::kUint16, [this] { return double(RangeMm(1)); }, true);
  f(
      "range", "right", LogType::kUint16, [this] { return double(RangeMm(3)); }, true);
  f("range", "zrange", LogType::kUint16,
    [this] { return std::round(double(flight_.z()) * 1000.0); });
  f("pm", "vbat", LogType::kFloat, [this] { return double(battery_v_); });
  f("supervisor", "info", LogType::kUint16, [this] { return double(supervisor_.Bits(clock_s_)); });
  f("kalman", "varPX", LogType::kFloat, [] { return 1e-4; });
  f("kalman", "varPY", LogType::kFloat, [] { return 1e-4; });
  f("kalman", "varPZ", LogType::kFloat, [] { return 1e-4; });
  const uint8_t ro_u8 = kParamReadOnly | static_cast<uint8_t>(ParamType::kUint8);
  const uint8_t u8 = static_cast<uint8_t>(ParamType::kUint8);
  const uint8_t f32 = static_cast<uint8_t>(ParamType::kFloat);
  params_ = {
      {"deck", "bcMultiranger", ro_u8, config_.multiranger_deck ? 1.0 : 0.0},
      {"deck", "bcFlow", ro_u8, 0.0},
      {"deck", "bcFlow2", ro_u8, config_.flow_deck ? 1.0 : 0.0},
      {"deck", "bcZRanger2", ro_u8, config_.flow_deck ? 1.0 : 0.0},
      {"kalman", "resetEstimation", u8, 0.0},
      {"stabilizer", "estimator", u8, 2.0},
      {"stabilizer", "controller", u8, 1.0},
      {"stabilizer", "stop", u8, 0.0},
      {"commander", "enHighLevel", u8, 1.0},
      {"hlCommander", "groupmask", u8, 0.0},
      {"hlCommander", "vtoff", f32, 0.5},
      {"hlCommander", "vland", f32, 0.5},
      {"locSrv", "extPosStdDev", f32, 0.01},
      {"locSrv", "extQuatStdDev", f32, 4.5e-3},
      {"multiranger", "filterMask", static_cast<uint8_t>(ParamType::kUint16), 2.0},
  };
  for (ParamVar& p : params_) p.default_value = p.value;
  // cflib caches a TOC under its CRC: a change of any name or type must change it.
  log_crc_ = 2166136261u;
  for (const LogVar& v : log_vars_) log_crc_ = Fnv(log_crc_, v.group + "." + v.name + char(v.type));
  param_crc_ = 2166136261u;
  for (const ParamVar& p : params_) {
    param_crc_ = Fnv(param_crc_, p.group + "." + p.name + char(p.type_byte));
  }
}

void FakeFirmware::set_decks(bool multiranger, bool flow) {
  FindParam("deck", "bcMultiranger")->value = multiranger ? 1.0 : 0.0;
  FindParam("deck", "bcFlow2")->value = flow ? 1.0 : 0.0;
  FindParam("deck", "bcZRanger2")->value = flow ? 1.0 : 0.0;
}

FakeFirmware::ParamVar* FakeFirmware::FindParam(const std::string& group, const std::string& name) {
  for (ParamVar& p : params_) {
    if (p.group == group && p.name == name) return &p;
  }
  return nullptr;
}

uint16_t FakeFirmware::RangeMm(int direction) const {
  const std::array<float, 4> r =
      engine::CastLasers(world_, {flight_.x(), flight_.y()}, config_.laser_range_m);
  const float m = r[static_cast<size_t>(direction)];
  if (!(m < config_.laser_range_m - 1e-3f)) return kNoReadingMm;  // nothing within reach
  return static_cast<uint16_t>(std::lround(m * 1000.0f));
}

void FakeFirmware::Handle(const CrtpPacket& in, double now_s, std::vector<CrtpPacket>* out) {
  ++packets_in_;
  last_rx_s_ = now_s;
  const size_t before = out->size();
  if (std::optional<SupervisorRequest> req = DecodeSupervisorRequest(in)) {
    supervisor_.Handle(*req, now_s, out);  // port 9, and its legacy homes on 13:0 and 6:1
    packets_out_ += out->size() - before;
    return;
  }
  const auto port = static_cast<CrtpPort>(in.port());
  switch (port) {
    case CrtpPort::kLink:
      HandleLink(in, out);
      break;
    case CrtpPort::kPlatform:
      if (in.channel() == 1 && in.size >= 1 && in.data[0] == 0x00) {
        out->push_back(EncodeProtocolVersionReply(config_.protocol_version));
      }
      break;
    case CrtpPort::kMemory:
      HandleMemory(in, out);
      break;
    case CrtpPort::kLog:
      if (in.channel() == 0) HandleLogToc(in, out);
      if (in.channel() == 1) HandleLogControl(in, now_s, out);
      break;
    case CrtpPort::kParam:
      HandleParam(in, out);
      break;
    case CrtpPort::kRpyt: {
      // cflib's close_link() sends RPYT (0, 0, 0, 0): thrust 0 with the CRTP priority, so the
      // motors stop (a flying drone drops). Attitude flight with thrust is not modelled.
      StatusOr<RpytSetpoint> sp = DecodeRpyt(in);
      if (sp.ok() && sp->thrust < kRpytMinThrust) flight_.OnSetpoint(GenericSetpoint{}, now_s);
      break;
    }
    case CrtpPort::kGenericSetpoint:
      if (in.channel() == 0) {
        StatusOr<GenericSetpoint> sp = DecodeGenericSetpoint(in);
        // The supervisor keeps the motors off while disarmed; a stop is always taken.
        if (sp.ok() && (supervisor_.can_fly() || sp->type == SetpointType::kStop)) {
          flight_.OnSetpoint(*sp, now_s);
        }
      } else if (in.channel() == 1 && DecodeNotifySetpointsStop(in).ok()) {
        flight_.OnNotifySetpointsStop();
      }
      break;
    case CrtpPort::kHighLevel:
      HandleHighLevel(in, now_s, out);
      break;
    case CrtpPort::kLocalization:
      HandleLocalization(in);
      break;
    default:
      break;  // the rest: accepted, no effect here
  }
  packets_out_ += out->size() - before;
}

void FakeFirmware::HandleLink(const CrtpPacket& in, std::vector<CrtpPacket>* out) {
  if (in.channel() == 0) {  // echo, unchanged
    CrtpPacket echo = in;
    echo.header = CrtpHeader(CrtpPort::kLink, 0, 0);
    out->push_back(echo);
  } else if (in.channel() == 1) {  // source: a full packet with the magic text
    CrtpPacket source;
    source.header = CrtpHeader(CrtpPort::kLink, 1, 0);
    source.size = kCrtpMaxData;
    std::memcpy(source.data.data(), kLinkSourceMagic, sizeof(kLinkSourceMagic) - 1);
    out->push_back(source);
  }
  // ch 2 sink: swallowed; ch 3 null packets never get here.
}

void FakeFirmware::HandleMemory(const CrtpPacket& in, std::vector<CrtpPacket>* out) {
  if (in.channel() != kMemoryInfoChannel || in.size < 1) return;
  // The emulator has no memories (no EEPROM, deck 1-wire or trajectory memory): count 0, and
  // any details request gets the short reply cflib reads as "no such memory".
  if (in.data[0] == kMemoryCmdCount) {
    out->push_back(
        MakePacket(CrtpHeader(CrtpPort::kMemory, kMemoryInfoChannel, 0), {kMemoryCmdCount, 0}));
  } else if (in.data[0] == kMemoryCmdDetails && in.size >= 2) {
    out->push_back(MakePacket(CrtpHeader(CrtpPort::kMemory, kMemoryInfoChannel, 0),
                              {kMemoryCmdDetails, in.data[1]}));
  }
}

void FakeFirmware::HandleHighLevel(const CrtpPacket& in, double now_s,
                                   std::vector<CrtpPacket>* out) {
  StatusOr<HlRequest> req = DecodeHlRequest(in);
  uint8_t error = kErrnoNoExec;
  if (req.ok()) {
    if (!supervisor_.can_fly() && req->command != HlCommand::kStop) {
      error = kErrnoBusy;  // disarmed, locked or crashed
    } else {
      // Go-to targets are in the estimator's frame; the flight model flies the world's.
      if ((req->command == HlCommand::kGoTo || req->command == HlCommand::kGoTo2) &&
          !req->go_to.relative) {
        req->go_to.x_m += origin_x_m_;
        req->go_to.y_m += origin_y_m_;
      }
      error = flight_.OnHighLevel(*req, now_s);
    }
  }
  out->push_back(EncodeHlReply(in, error));
}

void FakeFirmware::HandleLocalization(const CrtpPacket& in) {
  std::optional<ExternalPosition> pos;
  if (in.channel() == 0) {
    StatusOr<ExternalPosition> p = DecodeExternalPosition(in);
    if (p.ok()) pos = *p;
  } else if (in.channel() == 1 && in.size >= 1 && in.data[0] == 8) {  // EXT_POSE
    StatusOr<ExternalPose> p = DecodeExternalPose(in);
    if (p.ok()) pos = ExternalPosition{p->x_m, p->y_m, p->z_m};
  }
  if (!pos) return;
  ++external_positions_;
  last_external_ = *pos;
  // The Kalman filter trusts the mocap (std dev 1 cm): the estimate moves into its frame. The
  // emulator does it at once, for x and y (its floor is z = 0 in every frame).
  origin_x_m_ = flight_.x() - pos->x_m;
  origin_y_m_ = flight_.y() - pos->y_m;
}

void FakeFirmware::HandleLogToc(const CrtpPacket& in, std::vector<CrtpPacket>* out) {
  if (in.size == 1 && in.data[0] == 0x03) {
    TocInfo info;
    info.count = static_cast<uint16_t>(log_vars_.size());
    info.crc = log_crc_;
    info.max_blocks = kLogMaxBlocks;
    info.max_ops = kMaxLogVariables;
    out->push_back(EncodeTocInfo(CrtpPort::kLog, info));
  } else if (in.size == 3 && in.data[0] == 0x02) {
    const uint16_t id = static_cast<uint16_t>(in.data[1] | (in.data[2] << 8));
    if (id >= log_vars_.size()) {
      out->push_back(EncodeTocItemOutOfRange(CrtpPort::kLog));
      return;
    }
    const LogVar& v = log_vars_[id];
    StatusOr<CrtpPacket> p =
        EncodeTocItem(CrtpPort::kLog, {id, static_cast<uint8_t>(v.type), v.group, v.name});
    if (p.ok()) out->push_back(*p);
  }
}

FakeFirmware::Block* FakeFirmware::FindBlock(uint8_t id) {
  for (Block& b : blocks_) {
    if (b.id == id) return &b;
  }
  return nullptr;
}

size_t FakeFirmware::BlockBytes(const std::vector<LogVariable>& vars) const {
  size_t n = 0;
  for (const LogVariable& v : vars) n += LogTypeSize(v.fetch_as);
  return n;
}

void FakeFirmware::HandleLogControl(const CrtpPacket& in, double now_s,
                                    std::vector<CrtpPacket>* out) {
  StatusOr<LogControlRequest> req = DecodeLogControlRequest(in);
  if (!req.ok()) {
    if (in.size >= 1) {
      out->push_back(EncodeLogControlReply({static_cast<LogCommand>(in.data[0]),
                                            in.size >= 2 ? in.data[1] : uint8_t{0}, kErrnoNoExec}));
    }
    return;
  }
  LogControlReply reply{req->command, req->block_id, kErrnoOk};
  Block* block = FindBlock(req->block_id);
  int total_vars = 0;
  for (const Block& b : blocks_) total_vars += static_cast<int>(b.vars.size());
  auto vars_valid = [this, &req] {
    for (const LogVariable& v : req->variables) {
      if (v.var_id >= log_vars_.size() || LogTypeSize(v.fetch_as) == 0) return false;
    }
    return true;
  };
  switch (req->command) {
    case LogCommand::kCreateBlockV2:
      if (block != nullptr) {
        reply.error = kErrnoExists;
      } else if (static_cast<int>(blocks_.size()) >= kLogMaxBlocks ||
                 total_vars + static_cast<int>(req->variables.size()) > kMaxLogVariables) {
        reply.error = kErrnoNoMemory;
      } else if (!vars_valid()) {
        reply.error = kErrnoNoEntry;
      } else if (BlockBytes(req->variables) > kLogMaxBlockBytes) {
        reply.error = kErrnoE2Big;
      } else {
        Block b;
        b.id = req->block_id;
        b.vars = req->variables;
        blocks_.push_back(b);
      }
      break;
    case LogCommand::kAppendBlockV2:
      if (block == nullptr || !vars_valid()) {
        reply.error = kErrnoNoEntry;
      } else if (total_vars + static_cast<int>(req->variables.size()) > kMaxLogVariables) {
        reply.error = kErrnoNoMemory;
      } else {
        std::vector<LogVariable> all = block->vars;
        all.insert(all.end(), req->variables.begin(), req->variables.end());
        if (BlockBytes(all) > kLogMaxBlockBytes) {
          reply.error = kErrnoE2Big;
        } else {
          block->vars = all;
        }
      }
      break;
    case LogCommand::kStartBlock:
    case LogCommand::kStartBlockV2:
      if (block == nullptr) {
        reply.error = kErrnoNoEntry;
      } else {
        block->period_ms = req->period_ms;
        block->running = true;
        block->next_s = now_s;
      }
      break;
    case LogCommand::kStopBlock:
      if (block == nullptr) {
        reply.error = kErrnoNoEntry;
      } else {
        block->running = false;
      }
      break;
    case LogCommand::kDeleteBlock:
      if (block == nullptr) {
        reply.error = kErrnoNoEntry;
      } else {
        blocks_.erase(blocks_.begin() + (block - blocks_.data()));
      }
      break;
    case LogCommand::kReset:
      blocks_.clear();
      reply.block_id = 0;
      break;
  }
  out->push_back(EncodeLogControlReply(reply));
}

CrtpPacket FakeFirmware::BlockPacket(const Block& block, double now_s) const {
  LogData data;
  data.block_id = block.id;
  data.timestamp_ms = static_cast<uint32_t>((now_s - boot_s_) * 1000.0);
  for (const LogVariable& v : block.vars) {
    data.values_size += EncodeLogValue(v.fetch_as, log_vars_[v.var_id].read(),
                                       data.values.data() + data.values_size);
  }
  StatusOr<CrtpPacket> p = EncodeLogData(data);
  return p.ok() ? *p : NullPacket();
}

void FakeFirmware::Step(double now_s, std::vector<CrtpPacket>* out) {
  const double max_dt_s = 0.02;  // a late tick is integrated in small steps
  while (last_step_s_ < now_s) {
    const double dt_s = std::min(max_dt_s, now_s - last_step_s_);
    last_step_s_ += dt_s;
    flight_.Step(last_step_s_, dt_s);
  }
  clock_s_ = now_s;
  supervisor_.Step(now_s);
  const size_t before = out->size();
  for (Block& b : blocks_) {
    if (!b.running || now_s < b.next_s) continue;
    if (now_s - last_rx_s_ > kRadioTimeoutS) {
      // As the firmware: a block firing while the client is silent drops all blocks.
      blocks_.clear();
      break;
    }
    b.next_s = b.period_ms > 0 ? std::max(b.next_s + b.period_ms / 1000.0, now_s - 0.001) : 0.0;
    if (b.period_ms == 0) b.running = false;  // "send once"
    bool has_range = false;
    for (const LogVariable& v : b.vars) has_range = has_range || log_vars_[v.var_id].is_range;
    if (has_range && !stream_ranges_) continue;
    const CrtpPacket p = BlockPacket(b, now_s);
    if (!p.null()) out->push_back(p);
  }
  packets_out_ += out->size() - before;
}

FakeCrazyflieState FakeFirmware::state(double now_s) const {
  FakeCrazyflieState s;
  s.x_m = flight_.x();
  s.y_m = flight_.y();
  s.z_m = flight_.z();
  s.vx_mps = flight_.vx();
  s.vy_mps = flight_.vy();
  s.mode = flight_.mode();
  s.motors_on = flight_.motors_on();
  s.flying = flight_.flying();
  s.setpoints = flight_.setpoints();
  s.setpoint_age_s = flight_.last_setpoint_s() < 0 ? std::numeric_limits<double>::infinity()
                                                   : now_s - flight_.last_setpoint_s();
  s.log_blocks = static_cast<int>(blocks_.size());
  s.estimator_resets = estimator_resets_;
  s.external_positions = external_positions_;
  s.ext_x_m = last_external_.x_m;
  s.ext_y_m = last_external_.y_m;
  s.ext_z_m = last_external_.z_m;
  s.packets_in = packets_in_;
  s.packets_out = packets_out_;
  return s;
}

}  // namespace hw
