#include "hw/crtp_supervisor.h"

namespace hw {
namespace {

constexpr uint8_t kInfoChannel = 0;
constexpr uint8_t kCommandChannel = 1;
constexpr uint8_t kPlatformCommandChannel = 0;      // 13:0
constexpr uint8_t kLocalizationGenericChannel = 1;  // 6:1

uint8_t B(bool v) { return v ? uint8_t{1} : uint8_t{0}; }
uint8_t Cmd(SupervisorCommand c) { return static_cast<uint8_t>(c); }
uint8_t Reply(SupervisorCommand c) { return static_cast<uint8_t>(Cmd(c) | kSupervisorReplyBit); }

}  // namespace

CrtpPacket EncodeSupervisorBitfieldRequest() {
  return MakePacket(CrtpHeader(CrtpPort::kSupervisor, kInfoChannel),
                    {Cmd(SupervisorCommand::kGetStateBitfield)});
}

CrtpPacket EncodeSupervisorBitfieldReply(uint16_t bits) {
  return MakePacket(CrtpHeader(CrtpPort::kSupervisor, kInfoChannel, 0),
                    {Reply(SupervisorCommand::kGetStateBitfield), static_cast<uint8_t>(bits & 0xFF),
                     static_cast<uint8_t>(bits >> 8)});
}

std::optional<uint16_t> DecodeSupervisorBitfieldReply(const CrtpPacket& packet) {
  if (!packet.Is(CrtpPort::kSupervisor, kInfoChannel) || packet.size != 3 ||
      packet.data[0] != Reply(SupervisorCommand::kGetStateBitfield)) {
    return std::nullopt;
  }
  return static_cast<uint16_t>(packet.data[1] | (packet.data[2] << 8));
}

CrtpPacket EncodeSupervisorBitReply(uint8_t command, bool value) {
  return MakePacket(CrtpHeader(CrtpPort::kSupervisor, kInfoChannel, 0),
                    {static_cast<uint8_t>(command | kSupervisorReplyBit), B(value)});
}

CrtpPacket EncodeArmRequest(bool do_arm, int protocol_version) {
  const uint8_t arg = B(do_arm);
  if (protocol_version < kProtocolSupervisorPort) {
    return MakePacket(CrtpHeader(CrtpPort::kPlatform, kPlatformCommandChannel),
                      {Cmd(SupervisorCommand::kArm), arg});
  }
  return MakePacket(CrtpHeader(CrtpPort::kSupervisor, kCommandChannel),
                    {Cmd(SupervisorCommand::kArm), arg});
}

CrtpPacket EncodeArmReply(bool success, bool is_armed) {
  return MakePacket(CrtpHeader(CrtpPort::kSupervisor, kCommandChannel, 0),
                    {Reply(SupervisorCommand::kArm), B(success), B(is_armed)});
}

CrtpPacket EncodeEmergencyStop(int protocol_version) {
  if (protocol_version < kProtocolSupervisorPort) {
    return MakePacket(CrtpHeader(CrtpPort::kLocalization, kLocalizationGenericChannel),
                      {Cmd(SupervisorCommand::kEmergencyStop)});
  }
  return MakePacket(CrtpHeader(CrtpPort::kSupervisor, kCommandChannel),
                    {Cmd(SupervisorCommand::kEmergencyStop)});
}

CrtpPacket EncodeRecoverReply(bool success, bool recovered) {
  return MakePacket(CrtpHeader(CrtpPort::kSupervisor, kCommandChannel, 0),
                    {Reply(SupervisorCommand::kRecover), B(success), B(recovered)});
}

std::optional<SupervisorRequest> DecodeSupervisorRequest(const CrtpPacket& packet) {
  if (packet.size < 1) return std::nullopt;
  SupervisorRequest req;
  req.command = static_cast<SupervisorCommand>(packet.data[0]);
  const bool is_arm = req.command == SupervisorCommand::kArm;
  if (packet.Is(CrtpPort::kSupervisor, kInfoChannel)) {
    req.query = true;
    return packet.data[0] >= 0x01 && packet.data[0] <= 0x0C ? std::optional(req) : std::nullopt;
  }
  if (packet.Is(CrtpPort::kSupervisor, kCommandChannel) ||
      packet.Is(CrtpPort::kPlatform, kPlatformCommandChannel)) {
    req.legacy = packet.port() == static_cast<uint8_t>(CrtpPort::kPlatform);
    if (is_arm && packet.size == 2) {
      req.arg = packet.data[1] != 0;
      return req;
    }
    if (req.command == SupervisorCommand::kRecover && packet.size == 1) return req;
    if (req.legacy) return std::nullopt;  // 13:0 [00, on] is the continuous-wave test
    if ((req.command == SupervisorCommand::kEmergencyStop ||
         req.command == SupervisorCommand::kEmergencyStopWatchdog) &&
        packet.size == 1) {
      return req;
    }
    return std::nullopt;
  }
  if (packet.Is(CrtpPort::kLocalization, kLocalizationGenericChannel) && packet.size == 1 &&
      (req.command == SupervisorCommand::kEmergencyStop ||
       req.command == SupervisorCommand::kEmergencyStopWatchdog)) {
    req.legacy = true;
    return req;
  }
  return std::nullopt;
}

}  // namespace hw
