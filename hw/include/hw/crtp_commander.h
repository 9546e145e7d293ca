// Setpoint codecs: the generic commander (port 7 ch 0: stop, velocity-world and hover
// setpoints), its meta channel (7:1 notify-setpoints-stop), the legacy RPYT setpoint (port 3, which
// cflib sends with thrust 0 when it closes a link) and the high-level commander (port 8: take-off,
// land, go-to, stop and their 4-byte replies). Encoders are for the client, decoders for the
// emulator and tests. Thread-safe: pure functions.
#pragma once

#include <cstdint>

#include "hw/crtp.h"

namespace hw {

// Generic setpoint type ids (first data byte on 7:0).
enum class SetpointType : uint8_t {
  kStop = 0,
  kVelocityWorldLegacy = 1,  // fw negates the yaw rate
  kHoverLegacy = 5,          // fw negates the yaw rate
  kVelocityWorld = 8,        // protocol >= 9
  kHover = 10,               // protocol >= 9
};

// World-frame velocity.
struct VelocityWorldSetpoint {
  float vx_mps = 0.0f, vy_mps = 0.0f, vz_mps = 0.0f;
  float yawrate_dps = 0.0f;  // positive = counter-clockwise seen from above (cflib "left")
};

// Body-frame horizontal velocity at an absolute height.
struct HoverSetpoint {
  float vx_mps = 0.0f, vy_mps = 0.0f;
  float yawrate_dps = 0.0f;
  float z_m = 0.0f;
};

// protocol_version decides the ids: >= 9 sends 8/10 with the yaw rate as is, older firmware gets
// 1/5 with the yaw rate negated (the legacy ids negate it again), as cflib does.
CrtpPacket EncodeVelocityWorld(const VelocityWorldSetpoint& sp, int protocol_version);
CrtpPacket EncodeHover(const HoverSetpoint& sp, int protocol_version);
CrtpPacket EncodeStopSetpoint();  // 7:0 [00]: all modes off, motors off (drops if flying)
// 7:1 [00, remain_valid_ms u32]: the low-level commander hands priority back (so the high-level
// commander can fly again).
CrtpPacket EncodeNotifySetpointsStop(uint32_t remain_valid_ms);

// Legacy roll/pitch/yaw-rate/thrust setpoint (3:0, 14 bytes): thrust 0..65535, fw: < 1000 is 0.
struct RpytSetpoint {
  float roll_deg = 0.0f, pitch_deg = 0.0f, yawrate_dps = 0.0f;
  uint16_t thrust = 0;
};
// InvalidArgument for another port or a wrong size. pitch_deg is as sent (cflib negates it).
StatusOr<RpytSetpoint> DecodeRpyt(const CrtpPacket& packet);

// A decoded 7:0 packet. Yaw rates are in the client's convention (legacy ids un-negated).
struct GenericSetpoint {
  SetpointType type = SetpointType::kStop;
  VelocityWorldSetpoint velocity;  // kVelocityWorld*
  HoverSetpoint hover;             // kHover*
};
// InvalidArgument for another port, an unsupported type or a wrong size.
StatusOr<GenericSetpoint> DecodeGenericSetpoint(const CrtpPacket& packet);
// The remain-valid time of a 7:1 notify-stop, InvalidArgument otherwise.
StatusOr<uint32_t> DecodeNotifySetpointsStop(const CrtpPacket& packet);

// High-level commander command numbers (first data byte on 8:0).
enum class HlCommand : uint8_t {
  kSetGroupMask = 0,
  kTakeOff = 1,  // removed from fw after 2023-08
  kLand = 2,     // removed from fw after 2023-08
  kStop = 3,
  kGoTo = 4,  // protocol < 8
  kTakeOff2 = 7,
  kLand2 = 8,
  kGoTo2 = 12,  // protocol >= 8: adds "linear"
};
// From this protocol version on, go-to is GO_TO_2 (cflib's rule).
inline constexpr int kProtocolGoTo2 = 8;

// TAKEOFF_2 / LAND_2 payload: mask u8, height f32 (absolute), yaw f32 rad, useCurrentYaw u8,
// duration f32 (15 bytes with the command byte).
struct HlTakeOffLand {
  uint8_t group_mask = 0;  // 0 = all
  float height_m = 0.0f;
  float yaw_rad = 0.0f;
  bool use_current_yaw = false;
  float duration_s = 0.0f;
};

// GO_TO / GO_TO_2 payload: mask u8, relative u8, [linear u8,] x, y, z f32 m, yaw f32 rad,
// duration f32 s. Positions are in the estimator's frame; relative = from the current setpoint.
struct HlGoTo {
  uint8_t group_mask = 0;
  bool relative = false;
  bool linear = false;  // GO_TO_2 only: a straight line at constant speed, not a smooth curve
  float x_m = 0.0f, y_m = 0.0f, z_m = 0.0f, yaw_rad = 0.0f;
  float duration_s = 0.0f;
};

CrtpPacket EncodeHlTakeOff(const HlTakeOffLand& cmd);
CrtpPacket EncodeHlLand(const HlTakeOffLand& cmd);
CrtpPacket EncodeHlStop(uint8_t group_mask);  // 8:0 [03, mask]: stop the plan, motors off
// GO_TO_2 for protocol >= 8, else GO_TO (which has no "linear"), as cflib.
CrtpPacket EncodeHlGoTo(const HlGoTo& cmd, int protocol_version);

struct HlRequest {
  HlCommand command = HlCommand::kStop;
  uint8_t group_mask = 0;
  HlTakeOffLand take_off_land;  // kTakeOff2 / kLand2
  HlGoTo go_to;                 // kGoTo / kGoTo2
};
// InvalidArgument for other ports, short packets or commands the decoder does not know.
StatusOr<HlRequest> DecodeHlRequest(const CrtpPacket& packet);

// Reply on 8:0: the first 3 request bytes echoed, then errno (0 ok, 16 EBUSY, 8 ENOEXEC).
CrtpPacket EncodeHlReply(const CrtpPacket& request, uint8_t error);
// True when `reply` answers `request` (same port/channel and the first 3 bytes echoed).
bool IsHlReplyTo(const CrtpPacket& reply, const CrtpPacket& request);
inline uint8_t HlReplyError(const CrtpPacket& reply) { return reply.size >= 4 ? reply.data[3] : 0; }

}  // namespace hw
