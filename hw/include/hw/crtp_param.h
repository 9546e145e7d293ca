// Parameter subsystem codec (port 2): read (ch 1) and write (ch 2) by TOC id, with values typed
// by the TOC type byte. The TOC (ch 0) is in crtp_toc.h. Thread-safe: pure functions.
#pragma once

#include <array>
#include <cstdint>

#include "hw/crtp.h"

namespace hw {

// Type byte: low nibble = type code, then flags.
inline constexpr uint8_t kParamTypeMask = 0x0F;
inline constexpr uint8_t kParamExtended = 0x10;  // has extended info (e.g. persistable)
inline constexpr uint8_t kParamCore = 0x20;
inline constexpr uint8_t kParamReadOnly = 0x40;

enum class ParamType : uint8_t {
  kInt8 = 0x00,
  kInt16 = 0x01,
  kInt32 = 0x02,
  kInt64 = 0x03,
  kFp16 = 0x05,
  kFloat = 0x06,
  kDouble = 0x07,
  kUint8 = 0x08,
  kUint16 = 0x09,
  kUint32 = 0x0A,
  kUint64 = 0x0B,
};
// Value size in bytes of a type byte (flags ignored); 0 when the code is unknown.
size_t ParamTypeSize(uint8_t type_byte);

// Value bytes (integers saturate, NaN -> 0); returns the size, 0 for an unknown type.
size_t EncodeParamValue(uint8_t type_byte, double value, uint8_t* out /* >= 8 bytes */);
// InvalidArgument for an unknown type or a size mismatch.
StatusOr<double> DecodeParamValue(uint8_t type_byte, const uint8_t* bytes, size_t size);

CrtpPacket EncodeParamRead(uint16_t id);  // 2:1 [id u16]
// 2:2 [id u16, value]; InvalidArgument for an unknown type.
StatusOr<CrtpPacket> EncodeParamWrite(uint16_t id, uint8_t type_byte, double value);

// A reply on 2:1 ([id, 0, value] or [id, errno]) or 2:2 ([id, value] echo or [id, errno]), and
// the emulator's view of a read or write request.
struct ParamMessage {
  uint16_t id = 0;
  uint8_t error = 0;  // read replies: 0 ok, 2 ENOENT
  std::array<uint8_t, 8> value{};
  size_t value_size = 0;
};
// Read reply: [id, 0, value] (value_size >= 1) or [id, errno] when 3 bytes.
StatusOr<ParamMessage> DecodeParamReadReply(const CrtpPacket& packet);
// Write request / write echo: [id, value bytes].
StatusOr<ParamMessage> DecodeParamWrite(const CrtpPacket& packet);
// Firmware side.
CrtpPacket EncodeParamReadReply(const ParamMessage& reply);   // error != 0: [id, errno]
CrtpPacket EncodeParamWriteReply(const ParamMessage& reply);  // error != 0: [id, errno]

}  // namespace hw
