// Supervisor codecs (port 9, CRTP protocol >= 12; cflib's supervisor.py): the state bitfield on
// ch 0, arming, crash recovery, emergency stop and its watchdog on ch 1; and the older homes of
// the same commands that cflib falls back to below protocol 12 (arming and recovery on 13:0,
// emergency stop and its watchdog on 6:1). Replies set the command's high bit. Thread-safe: pure
// functions.
#pragma once

#include <cstdint>
#include <optional>

#include "hw/crtp.h"

namespace hw {

inline constexpr int kProtocolSupervisorPort = 12;  // cflib: below it, the legacy fallbacks

enum class SupervisorCommand : uint8_t {
  kArm = 0x01,                    // ch 1 [01, do_arm] -> [81, success, is_armed]
  kRecover = 0x02,                // ch 1 [02] -> [82, success, recovered]
  kEmergencyStop = 0x03,          // ch 1 [03], no reply: motors off, locked until reboot
  kEmergencyStopWatchdog = 0x04,  // ch 1 [04], no reply: e-stop unless repeated within 1 s
  kGetStateBitfield = 0x0C,       // ch 0 [0C] -> [8C, bits u16]
};
inline constexpr uint8_t kSupervisorReplyBit = 0x80;

// Bit numbers of the state bitfield (also the log variable supervisor.info).
enum class SupervisorBit : int {
  kCanBeArmed = 0,
  kIsArmed = 1,
  kAutoArm = 2,
  kCanFly = 3,
  kIsFlying = 4,
  kIsTumbled = 5,
  kIsLocked = 6,
  kIsCrashed = 7,
  kHlControlActive = 8,
  kHlTrajectoryFinished = 9,
  kHlControlDisabled = 10,
};
constexpr uint16_t SupervisorMask(SupervisorBit bit) {
  return static_cast<uint16_t>(1u << static_cast<int>(bit));
}

CrtpPacket EncodeSupervisorBitfieldRequest();
CrtpPacket EncodeSupervisorBitfieldReply(uint16_t bits);  // firmware side
std::optional<uint16_t> DecodeSupervisorBitfieldReply(const CrtpPacket& packet);
// One bit as one byte, for the single-bit queries 0x01..0x0B on ch 0 (firmware side).
CrtpPacket EncodeSupervisorBitReply(uint8_t command, bool value);

// Arming: port 9 from protocol 12, else 13:0 [01, do_arm] (no reply there), as cflib.
CrtpPacket EncodeArmRequest(bool do_arm, int protocol_version);
CrtpPacket EncodeArmReply(bool success, bool is_armed);  // firmware side (port 9)
// Emergency stop: port 9 from protocol 12, else 6:1 [03], as cflib.
CrtpPacket EncodeEmergencyStop(int protocol_version);
CrtpPacket EncodeRecoverReply(bool success, bool recovered);  // firmware side (port 9)

// A supervisor command however it came (9:1, or the legacy 13:0 / 6:1 forms); nullopt for any
// other packet. `arg` is do_arm for kArm.
struct SupervisorRequest {
  SupervisorCommand command = SupervisorCommand::kGetStateBitfield;
  bool arg = false;
  bool legacy = false;  // came on 13:0 or 6:1 (no reply is sent there)
  bool query = false;   // ch 0: 0x0C the bitfield, 0x01..0x0B one bit (command - 1)
};
std::optional<SupervisorRequest> DecodeSupervisorRequest(const CrtpPacket& packet);

}  // namespace hw
