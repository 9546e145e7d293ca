#include "hw/crtp_log.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "bytes.h"

namespace hw {
namespace {

StatusOr<CrtpPacket> BlockVars(LogCommand command, uint8_t block_id,
                               const std::vector<LogVariable>& vars) {
  if (vars.size() > kLogMaxVarsPerPacket) {
    return Status::InvalidArgument(
        "variables", std::to_string(vars.size()) + " log variables do not fit one packet (max 9)");
  }
  CrtpPacket p;
  p.header = CrtpHeader(CrtpPort::kLog, 1);
  ByteWriter w(p.data.data(), kCrtpMaxData);
  w.U8(static_cast<uint8_t>(command));
  w.U8(block_id);
  for (const LogVariable& v : vars) {
    w.U8(static_cast<uint8_t>(v.fetch_as));
    w.U16(v.var_id);
  }
  p.size = static_cast<uint8_t>(w.size());
  return p;
}

template <class T>
T Saturate(double v) {
  if (std::isnan(v)) return 0;
  const double lo = static_cast<double>(std::numeric_limits<T>::lowest());
  const double hi = static_cast<double>(std::numeric_limits<T>::max());
  return static_cast<T>(std::round(std::clamp(v, lo, hi)));
}

}  // namespace

size_t LogTypeSize(uint8_t type) {
  switch (static_cast<LogType>(type)) {
    case LogType::kUint8:
    case LogType::kInt8:
      return 1;
    case LogType::kUint16:
    case LogType::kInt16:
    case LogType::kFp16:
      return 2;
    case LogType::kUint32:
    case LogType::kInt32:
    case LogType::kFloat:
      return 4;
  }
  return 0;
}

StatusOr<CrtpPacket> EncodeLogCreateBlock(uint8_t block_id, const std::vector<LogVariable>& vars) {
  return BlockVars(LogCommand::kCreateBlockV2, block_id, vars);
}

StatusOr<CrtpPacket> EncodeLogAppendBlock(uint8_t block_id, const std::vector<LogVariable>& vars) {
  return BlockVars(LogCommand::kAppendBlockV2, block_id, vars);
}

CrtpPacket EncodeLogStartBlock(uint8_t block_id, uint8_t period_10ms) {
  return MakePacket(CrtpHeader(CrtpPort::kLog, 1),
                    {static_cast<uint8_t>(LogCommand::kStartBlock), block_id, period_10ms});
}

CrtpPacket EncodeLogStopBlock(uint8_t block_id) {
  return MakePacket(CrtpHeader(CrtpPort::kLog, 1),
                    {static_cast<uint8_t>(LogCommand::kStopBlock), block_id});
}

CrtpPacket EncodeLogDeleteBlock(uint8_t block_id) {
  return MakePacket(CrtpHeader(CrtpPort::kLog, 1),
                    {static_cast<uint8_t>(LogCommand::kDeleteBlock), block_id});
}

CrtpPacket EncodeLogReset() {
  return MakePacket(CrtpHeader(CrtpPort::kLog, 1), {static_cast<uint8_t>(LogCommand::kReset)});
}

uint8_t LogPeriod10ms(int period_ms) {
  return static_cast<uint8_t>(std::clamp((period_ms + 5) / 10, 1, 254));
}

StatusOr<LogControlRequest> DecodeLogControlRequest(const CrtpPacket& packet) {
  if (!packet.Is(CrtpPort::kLog, 1) || packet.size < 1) {
    return Status::InvalidArgument("packet",
                                   "not a log control request: " + PacketToString(packet));
  }
  LogControlRequest req;
  req.command = static_cast<LogCommand>(packet.data[0]);
  ByteReader r(packet.data.data() + 1, packet.size - 1u);
  switch (req.command) {
    case LogCommand::kReset:
      return req;
    case LogCommand::kDeleteBlock:
    case LogCommand::kStopBlock:
      req.block_id = r.U8();
      break;
    case LogCommand::kStartBlock:
      req.block_id = r.U8();
      req.period_ms = 10 * r.U8();
      break;
    case LogCommand::kStartBlockV2:
      req.block_id = r.U8();
      req.period_ms = r.U16();
      break;
    case LogCommand::kCreateBlockV2:
    case LogCommand::kAppendBlockV2:
      req.block_id = r.U8();
      if (r.remaining() % 3 != 0) {
        return Status::InvalidArgument(
            "packet", "log block entries are 3 bytes each: " + PacketToString(packet));
      }
      while (r.remaining() > 0) {
        LogVariable v;
        v.fetch_as = static_cast<LogType>(r.U8() & 0x0F);  // high nibble: storage type, ignored
        v.var_id = r.U16();
        req.variables.push_back(v);
      }
      break;
    default:
      return Status::InvalidArgument(
          "packet", "unknown log control command " + std::to_string(packet.data[0]));
  }
  if (r.short_read()) {
    return Status::InvalidArgument("packet",
                                   "truncated log control request: " + PacketToString(packet));
  }
  return req;
}

CrtpPacket EncodeLogControlReply(const LogControlReply& reply) {
  return MakePacket(CrtpHeader(CrtpPort::kLog, 1, 0),
                    {static_cast<uint8_t>(reply.command), reply.block_id, reply.error});
}

StatusOr<LogControlReply> DecodeLogControlReply(const CrtpPacket& packet) {
  if (!packet.Is(CrtpPort::kLog, 1) || packet.size != 3) {
    return Status::InvalidArgument("packet", "not a log control reply: " + PacketToString(packet));
  }
  LogControlReply reply;
  reply.command = static_cast<LogCommand>(packet.data[0]);
  reply.block_id = packet.data[1];
  reply.error = packet.data[2];
  return reply;
}

StatusOr<CrtpPacket> EncodeLogData(const LogData& data) {
  if (data.values_size > kLogMaxBlockBytes) {
    return Status::InvalidArgument("values", "a log block carries at most 26 bytes");
  }
  CrtpPacket p;
  p.header = CrtpHeader(CrtpPort::kLog, 2, 0);
  ByteWriter w(p.data.data(), kCrtpMaxData);
  w.U8(data.block_id);
  w.U24(data.timestamp_ms & 0xFFFFFFu);
  w.Raw(data.values.data(), data.values_size);
  p.size = static_cast<uint8_t>(w.size());
  return p;
}

StatusOr<LogData> DecodeLogData(const CrtpPacket& packet) {
  if (!packet.Is(CrtpPort::kLog, 2) || packet.size < 4) {
    return Status::InvalidArgument("packet", "not a log data packet: " + PacketToString(packet));
  }
  LogData d;
  ByteReader r(packet.data.data(), packet.size);
  d.block_id = r.U8();
  d.timestamp_ms = r.U24();
  d.values_size = r.remaining();
  r.Raw(d.values.data(), d.values_size);
  return d;
}

Status DecodeLogValues(const std::vector<LogType>& types, const uint8_t* bytes, size_t size,
                       double* out) {
  size_t want = 0;
  for (LogType t : types) want += LogTypeSize(t);
  if (want != size) {
    return Status::Corrupt("log block carries " + std::to_string(size) + " bytes, its " +
                           std::to_string(types.size()) + " variables need " +
                           std::to_string(want));
  }
  ByteReader r(bytes, size);
  for (size_t i = 0; i < types.size(); ++i) {
    switch (types[i]) {
      case LogType::kUint8:
        out[i] = r.U8();
        break;
      case LogType::kUint16:
        out[i] = r.U16();
        break;
      case LogType::kUint32:
        out[i] = r.U32();
        break;
      case LogType::kInt8:
        out[i] = static_cast<int8_t>(r.U8());
        break;
      case LogType::kInt16:
        out[i] = r.I16();
        break;
      case LogType::kInt32:
        out[i] = static_cast<int32_t>(r.U32());
        break;
      case LogType::kFloat:
        out[i] = static_cast<double>(r.F32());
        break;
      case LogType::kFp16:
        out[i] = static_cast<double>(HalfToFloat(r.U16()));
        break;
      default:
        return Status::Corrupt("unknown log type " + std::to_string(int(types[i])));
    }
  }
  return Status::Ok();
}

size_t EncodeLogValue(LogType type, double value, uint8_t* out) {
  ByteWriter w(out, 4);
  switch (type) {
    case LogType::kUint8:
      w.U8(Saturate<uint8_t>(value));
      break;
    case LogType::kUint16:
      w.U16(Saturate<uint16_t>(value));
      break;
    case LogType::kUint32:
      w.U32(Saturate<uint32_t>(value));
      break;
    case LogType::kInt8:
      w.U8(static_cast<uint8_t>(Saturate<int8_t>(value)));
      break;
    case LogType::kInt16:
      w.I16(Saturate<int16_t>(value));
      break;
    case LogType::kInt32:
      w.U32(static_cast<uint32_t>(Saturate<int32_t>(value)));
      break;
    case LogType::kFloat:
      w.F32(static_cast<float>(value));
      break;
    case LogType::kFp16:
      w.U16(FloatToHalf(static_cast<float>(value)));
      break;
  }
  return w.size();
}

float HalfToFloat(uint16_t half) {
  const uint32_t sign = (half >> 15) & 1u;
  const int exponent = (half >> 10) & 0x1F;
  const uint32_t mantissa = half & 0x3FFu;
  float magnitude;
  if (exponent == 0) {
    magnitude = std::ldexp(static_cast<float>(mantissa), -24);  // subnormal
  } else if (exponent == 31) {
    magnitude = mantissa == 0 ? std::numeric_limits<float>::infinity()
                              : std::numeric_limits<float>::quiet_NaN();
  } else {
    magnitude = std::ldexp(static_cast<float>(mantissa | 0x400u), exponent - 25);
  }
  return sign ? -magnitude : magnitude;
}

uint16_t FloatToHalf(float value) {
  uint32_t bits;
  std::memcpy(&bits, &value, 4);
  const uint16_t sign = static_cast<uint16_t>((bits >> 16) & 0x8000u);
  if (std::isnan(value)) return static_cast<uint16_t>(sign | 0x7E00u);
  const float a = std::fabs(value);
  if (a >= 65520.0f) return static_cast<uint16_t>(sign | 0x7C00u);  // rounds to inf
  if (a < std::ldexp(1.0f, -14)) {
    // Subnormal: units of 2^-24, rounded to nearest even by nearbyint's default mode.
    return static_cast<uint16_t>(sign | static_cast<uint16_t>(std::nearbyint(std::ldexp(a, 24))));
  }
  int e;
  const float m = std::frexp(a, &e);  // a = m * 2^e, m in [0.5, 1)
  // 11 significant bits: value in units of 2^(e-11), rounded to nearest even.
  uint32_t sig = static_cast<uint32_t>(std::nearbyint(std::ldexp(m, 11)));
  if (sig == 2048) {  // rounding carried into the next power of two
    sig = 1024;
    ++e;
  }
  const uint32_t exponent = static_cast<uint32_t>(e - 1 + 15);
  if (exponent >= 31) return static_cast<uint16_t>(sign | 0x7C00u);
  return static_cast<uint16_t>(sign | (exponent << 10) | (sig & 0x3FFu));
}

}  // namespace hw
