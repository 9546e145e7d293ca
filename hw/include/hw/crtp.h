// CRTP, the Crazyflie's packet protocol: one header byte (port, link bits, channel) and up to 30
// data bytes. This header has the packet type, the port numbers and the small platform/link
// messages used to connect (protocol version, echo). The commander, log, param and localization
// codecs are in crtp_*.h. All layouts are little-endian and packed, as the Crazyflie firmware
// and Bitcraze's cflib have them (tests/cflib holds the emulator to cflib). Thread-safe: plain
// values and pure functions.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <optional>
#include <string>

#include "engine/status.h"

namespace hw {

using engine::Status;
using engine::StatusOr;

inline constexpr size_t kCrtpMaxData = 30;  // CRTP_MAX_DATA_SIZE: a packet is 1..31 bytes

enum class CrtpPort : uint8_t {
  kConsole = 0,
  kParam = 2,
  kRpyt = 3,
  kMemory = 4,
  kLog = 5,
  kLocalization = 6,
  kGenericSetpoint = 7,  // ch 0 setpoints, ch 1 meta commands
  kHighLevel = 8,
  kSupervisor = 9,
  kPlatform = 13,  // ch 0 commands, ch 1 version, ch 2 app channel
  kDebug = 14,
  kLink = 15,  // ch 0 echo, ch 1 source, ch 2 sink, ch 3 null
};

// Header byte = port << 4 | link bits (3..2) | channel. cflib sets both link bits on uplink
// (legacy bootloader compatibility); the firmware builds its headers with them cleared.
inline constexpr uint8_t kLinkBitsUplink = 0x0C;
inline constexpr uint8_t kNullHeader = 0xFF;  // the 1-byte poll packet

constexpr uint8_t CrtpHeader(CrtpPort port, uint8_t channel, uint8_t link_bits = kLinkBitsUplink) {
  return static_cast<uint8_t>((static_cast<uint8_t>(port) << 4) | (link_bits & 0x0C) |
                              (channel & 0x03));
}
constexpr uint8_t HeaderPort(uint8_t header) { return header >> 4; }
constexpr uint8_t HeaderChannel(uint8_t header) { return header & 0x03; }
// Null packets (port 15 ch 3 with any link bits) carry nothing; receivers drop them.
constexpr bool IsNullHeader(uint8_t header) { return (header & 0xF3) == 0xF3; }

// One CRTP packet. `data` beyond `size` is unspecified.
struct CrtpPacket {
  uint8_t header = kNullHeader;
  uint8_t size = 0;  // 0..kCrtpMaxData
  std::array<uint8_t, kCrtpMaxData> data{};

  uint8_t port() const { return HeaderPort(header); }
  uint8_t channel() const { return HeaderChannel(header); }
  bool Is(CrtpPort p, uint8_t ch) const {
    return port() == static_cast<uint8_t>(p) && channel() == ch;
  }
  bool null() const { return IsNullHeader(header); }
};

// A packet from its parts; InvalidArgument when data is longer than 30 bytes.
StatusOr<CrtpPacket> MakePacket(uint8_t header, const uint8_t* data, size_t size);
CrtpPacket MakePacket(uint8_t header, std::initializer_list<uint8_t> data);  // REQUIRES <= 30
// Wire form (header + data, 1..31 bytes) and back. Parse: InvalidArgument for 0 or > 31 bytes.
size_t PacketToBytes(const CrtpPacket& packet, uint8_t* out /* >= 31 bytes */);
StatusOr<CrtpPacket> PacketFromBytes(const uint8_t* bytes, size_t size);
bool SamePacket(const CrtpPacket& a, const CrtpPacket& b);  // header and data bytes
std::string PacketToString(const CrtpPacket& packet);       // "7:0 [08 00 00 ...]" for messages

// Error numbers the firmware puts in replies (log control, high-level commander, params).
inline constexpr uint8_t kErrnoOk = 0;
inline constexpr uint8_t kErrnoNoEntry = 2;    // ENOENT: unknown block, variable or param id
inline constexpr uint8_t kErrnoE2Big = 7;      // E2BIG: log block over 26 bytes
inline constexpr uint8_t kErrnoNoExec = 8;     // ENOEXEC: unknown command
inline constexpr uint8_t kErrnoNoMemory = 12;  // ENOMEM: no free log block or variable slot
inline constexpr uint8_t kErrnoBusy = 16;      // EBUSY: the supervisor does not allow flight
inline constexpr uint8_t kErrnoExists = 17;    // EEXIST: log block id already exists

inline CrtpPacket NullPacket() { return CrtpPacket{}; }

// Platform version (13:1): request [00]; reply [00, version as int32 LE], cflib reads byte 1.
CrtpPacket EncodeProtocolVersionRequest();
CrtpPacket EncodeProtocolVersionReply(int version);  // firmware side (the emulator)
// The protocol version, or nullopt if `packet` is not a version reply.
std::optional<int> DecodeProtocolVersionReply(const CrtpPacket& packet);
// From this version on, generic setpoints use ids 8/9/10 with the yaw rate as is.
inline constexpr int kProtocolNewSetpointIds = 9;

// Link echo (15:0): the peer sends it back unchanged; cflib pings [00, f64 timestamp].
CrtpPacket EncodeEchoPing(double timestamp_s);
std::optional<double> DecodeEchoPing(const CrtpPacket& packet);

}  // namespace hw
