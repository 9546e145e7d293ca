#include "hw/crtp_param.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "bytes.h"
#include "hw/crtp_log.h"

namespace hw {
namespace {

template <class T>
T Saturate(double v) {
  if (std::isnan(v)) return 0;
  const double lo = static_cast<double>(std::numeric_limits<T>::lowest());
  const double hi = static_cast<double>(std::numeric_limits<T>::max());
  if (v <= lo) return std::numeric_limits<T>::lowest();
  if (v >= hi) return std::numeric_limits<T>::max();
  return static_cast<T>(std::round(v));  // in range here, so the cast is defined
}

}  // namespace

size_t ParamTypeSize(uint8_t type_byte) {
  switch (static_cast<ParamType>(type_byte & kParamTypeMask)) {
    case ParamType::kInt8:
    case ParamType::kUint8:
      return 1;
    case ParamType::kInt16:
    case ParamType::kUint16:
    case ParamType::kFp16:
      return 2;
    case ParamType::kInt32:
    case ParamType::kUint32:
    case ParamType::kFloat:
      return 4;
    case ParamType::kInt64:
    case ParamType::kUint64:
    case ParamType::kDouble:
      return 8;
  }
  return 0;
}

size_t EncodeParamValue(uint8_t type_byte, double value, uint8_t* out) {
  ByteWriter w(out, 8);
  switch (static_cast<ParamType>(type_byte & kParamTypeMask)) {
    case ParamType::kInt8:
      w.U8(static_cast<uint8_t>(Saturate<int8_t>(value)));
      break;
    case ParamType::kInt16:
      w.I16(Saturate<int16_t>(value));
      break;
    case ParamType::kInt32:
      w.U32(static_cast<uint32_t>(Saturate<int32_t>(value)));
      break;
    case ParamType::kInt64:
      w.U64(static_cast<uint64_t>(Saturate<int64_t>(value)));
      break;
    case ParamType::kUint8:
      w.U8(Saturate<uint8_t>(value));
      break;
    case ParamType::kUint16:
      w.U16(Saturate<uint16_t>(value));
      break;
    case ParamType::kUint32:
      w.U32(Saturate<uint32_t>(value));
      break;
    case ParamType::kUint64:
      w.U64(Saturate<uint64_t>(value));
      break;
    case ParamType::kFp16:
      w.U16(FloatToHalf(static_cast<float>(value)));
      break;
    case ParamType::kFloat:
      w.F32(static_cast<float>(value));
      break;
    case ParamType::kDouble:
      w.F64(value);
      break;
  }
  return w.size();
}

StatusOr<double> DecodeParamValue(uint8_t type_byte, const uint8_t* bytes, size_t size) {
  const size_t want = ParamTypeSize(type_byte);
  if (want == 0) {
    return Status::InvalidArgument("type", "unknown param type " + std::to_string(type_byte));
  }
  if (size != want) {
    return Status::InvalidArgument("value", "param value is " + std::to_string(size) +
                                                " bytes, its type needs " + std::to_string(want));
  }
  ByteReader r(bytes, size);
  switch (static_cast<ParamType>(type_byte & kParamTypeMask)) {
    case ParamType::kInt8:
      return static_cast<double>(static_cast<int8_t>(r.U8()));
    case ParamType::kInt16:
      return static_cast<double>(r.I16());
    case ParamType::kInt32:
      return static_cast<double>(static_cast<int32_t>(r.U32()));
    case ParamType::kInt64:
      return static_cast<double>(static_cast<int64_t>(r.U64()));
    case ParamType::kUint8:
      return static_cast<double>(r.U8());
    case ParamType::kUint16:
      return static_cast<double>(r.U16());
    case ParamType::kUint32:
      return static_cast<double>(r.U32());
    case ParamType::kUint64:
      return static_cast<double>(r.U64());
    case ParamType::kFp16:
      return static_cast<double>(HalfToFloat(r.U16()));
    case ParamType::kFloat:
      return static_cast<double>(r.F32());
    case ParamType::kDouble:
      return r.F64();
  }
  return Status::InvalidArgument("type", "unknown param type " + std::to_string(type_byte));
}

CrtpPacket EncodeParamRead(uint16_t id) {
  return MakePacket(CrtpHeader(CrtpPort::kParam, 1),
                    {static_cast<uint8_t>(id), static_cast<uint8_t>(id >> 8)});
}

StatusOr<CrtpPacket> EncodeParamWrite(uint16_t id, uint8_t type_byte, double value) {
  CrtpPacket p;
  p.header = CrtpHeader(CrtpPort::kParam, 2);
  p.data[0] = static_cast<uint8_t>(id);
  p.data[1] = static_cast<uint8_t>(id >> 8);
  const size_t n = EncodeParamValue(type_byte, value, p.data.data() + 2);
  if (n == 0) {
    return Status::InvalidArgument("type", "unknown param type " + std::to_string(type_byte));
  }
  p.size = static_cast<uint8_t>(2 + n);
  return p;
}

StatusOr<ParamMessage> DecodeParamReadReply(const CrtpPacket& packet) {
  if (!packet.Is(CrtpPort::kParam, 1) || packet.size < 3 || packet.size > 11) {
    return Status::InvalidArgument("packet", "not a param read reply: " + PacketToString(packet));
  }
  ParamMessage m;
  m.id = static_cast<uint16_t>(packet.data[0] | (packet.data[1] << 8));
  m.error = packet.data[2];
  if (packet.size == 3) {
    if (m.error == 0) m.error = kErrnoNoEntry;  // a reply without value is an error
    return m;
  }
  m.value_size = packet.size - 3u;
  std::copy_n(packet.data.begin() + 3, m.value_size, m.value.begin());
  return m;
}

StatusOr<ParamMessage> DecodeParamWrite(const CrtpPacket& packet) {
  if (!packet.Is(CrtpPort::kParam, 2) || packet.size < 3 || packet.size > 10) {
    return Status::InvalidArgument("packet", "not a param write: " + PacketToString(packet));
  }
  ParamMessage m;
  m.id = static_cast<uint16_t>(packet.data[0] | (packet.data[1] << 8));
  m.value_size = packet.size - 2u;
  std::copy_n(packet.data.begin() + 2, m.value_size, m.value.begin());
  return m;
}

CrtpPacket EncodeParamReadReply(const ParamMessage& reply) {
  CrtpPacket p;
  p.header = CrtpHeader(CrtpPort::kParam, 1, 0);
  p.data[0] = static_cast<uint8_t>(reply.id);
  p.data[1] = static_cast<uint8_t>(reply.id >> 8);
  p.data[2] = reply.error;
  p.size = 3;
  if (reply.error == 0) {
    std::copy_n(reply.value.begin(), reply.value_size, p.data.begin() + 3);
    p.size = static_cast<uint8_t>(3 + reply.value_size);
  }
  return p;
}

CrtpPacket EncodeParamWriteReply(const ParamMessage& reply) {
  CrtpPacket p;
  p.header = CrtpHeader(CrtpPort::kParam, 2, 0);
  p.data[0] = static_cast<uint8_t>(reply.id);
  p.data[1] = static_cast<uint8_t>(reply.id >> 8);
  if (reply.error != 0) {
    p.data[2] = reply.error;
    p.size = 3;
  } else {
    std::copy_n(reply.value.begin(), reply.value_size, p.data.begin() + 2);
    p.size = static_cast<uint8_t>(2 + reply.value_size);
  }
  return p;
}

}  // namespace hw
