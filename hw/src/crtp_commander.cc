#include "hw/crtp_commander.h"

#include "bytes.h"

namespace hw {
namespace {

CrtpPacket Setpoint(SetpointType type, float a, float b, float c, float d) {
  CrtpPacket p;
  p.header = CrtpHeader(CrtpPort::kGenericSetpoint, 0);
  ByteWriter w(p.data.data(), kCrtpMaxData);
  w.U8(static_cast<uint8_t>(type));
  w.F32(a);
  w.F32(b);
  w.F32(c);
  w.F32(d);
  p.size = static_cast<uint8_t>(w.size());
  return p;
}

CrtpPacket TakeOffLand(HlCommand command, const HlTakeOffLand& cmd) {
  CrtpPacket p;
  p.header = CrtpHeader(CrtpPort::kHighLevel, 0);
  ByteWriter w(p.data.data(), kCrtpMaxData);
  w.U8(static_cast<uint8_t>(command));
  w.U8(cmd.group_mask);
  w.F32(cmd.height_m);
  w.F32(cmd.yaw_rad);
  w.U8(cmd.use_current_yaw ? 1 : 0);
  w.F32(cmd.duration_s);
  p.size = static_cast<uint8_t>(w.size());
  return p;
}

}  // namespace

CrtpPacket EncodeVelocityWorld(const VelocityWorldSetpoint& sp, int protocol_version) {
  const bool modern = protocol_version >= kProtocolNewSetpointIds;
  return Setpoint(modern ? SetpointType::kVelocityWorld : SetpointType::kVelocityWorldLegacy,
                  sp.vx_mps, sp.vy_mps, sp.vz_mps, modern ? sp.yawrate_dps : -sp.yawrate_dps);
}

CrtpPacket EncodeHover(const HoverSetpoint& sp, int protocol_version) {
  const bool modern = protocol_version >= kProtocolNewSetpointIds;
  return Setpoint(modern ? SetpointType::kHover : SetpointType::kHoverLegacy, sp.vx_mps, sp.vy_mps,
                  modern ? sp.yawrate_dps : -sp.yawrate_dps, sp.z_m);
}

CrtpPacket EncodeStopSetpoint() {
  return MakePacket(CrtpHeader(CrtpPort::kGenericSetpoint, 0),
                    {static_cast<uint8_t>(SetpointType::kStop)});
}

CrtpPacket EncodeNotifySetpointsStop(uint32_t remain_valid_ms) {
  CrtpPacket p;
  p.header = CrtpHeader(CrtpPort::kGenericSetpoint, 1);
  ByteWriter w(p.data.data(), kCrtpMaxData);
  w.U8(0x00);
  w.U32(remain_valid_ms);
  p.size = static_cast<uint8_t>(w.size());
  return p;
}

StatusOr<GenericSetpoint> DecodeGenericSetpoint(const CrtpPacket& packet) {
  if (!packet.Is(CrtpPort::kGenericSetpoint, 0) || packet.size < 1) {
    return Status::InvalidArgument("packet", "not a generic setpoint: " + PacketToString(packet));
  }
  GenericSetpoint sp;
  sp.type = static_cast<SetpointType>(packet.data[0]);
  ByteReader r(packet.data.data() + 1, packet.size - 1u);
  switch (sp.type) {
    case SetpointType::kStop:
      if (packet.size != 1) break;
      return sp;
    case SetpointType::kVelocityWorld:
    case SetpointType::kVelocityWorldLegacy: {
      if (packet.size != 17) break;
      sp.velocity.vx_mps = r.F32();
      sp.velocity.vy_mps = r.F32();
      sp.velocity.vz_mps = r.F32();
      const float yawrate = r.F32();
      sp.velocity.yawrate_dps = sp.type == SetpointType::kVelocityWorld ? yawrate : -yawrate;
      return sp;
    }
    case SetpointType::kHover:
    case SetpointType::kHoverLegacy: {
      if (packet.size != 17) break;
      sp.hover.vx_mps = r.F32();
      sp.hover.vy_mps = r.F32();
      const float yawrate = r.F32();
      sp.hover.yawrate_dps = sp.type == SetpointType::kHover ? yawrate : -yawrate;
      sp.hover.z_m = r.F32();
      return sp;
    }
    default:
      return Status::InvalidArgument("packet",
                                     "unsupported setpoint type " + std::to_string(packet.data[0]));
  }
  return Status::InvalidArgument("packet", "setpoint type " + std::to_string(packet.data[0]) +
                                               " with wrong size " + std::to_string(packet.size));
}

StatusOr<uint32_t> DecodeNotifySetpointsStop(const CrtpPacket& packet) {
  if (!packet.Is(CrtpPort::kGenericSetpoint, 1) || packet.size != 5 || packet.data[0] != 0x00) {
    return Status::InvalidArgument("packet",
                                   "not a notify-setpoints-stop: " + PacketToString(packet));
  }
  ByteReader r(packet.data.data() + 1, 4);
  return r.U32();
}

CrtpPacket EncodeHlTakeOff(const HlTakeOffLand& cmd) {
  return TakeOffLand(HlCommand::kTakeOff2, cmd);
}

CrtpPacket EncodeHlLand(const HlTakeOffLand& cmd) { return TakeOffLand(HlCommand::kLand2, cmd); }

CrtpPacket EncodeHlGoTo(const HlGoTo& cmd, int protocol_version) {
  const bool v2 = protocol_version >= kProtocolGoTo2;
  CrtpPacket p;
  p.header = CrtpHeader(CrtpPort::kHighLevel, 0);
  ByteWriter w(p.data.data(), kCrtpMaxData);
  w.U8(static_cast<uint8_t>(v2 ? HlCommand::kGoTo2 : HlCommand::kGoTo));
  w.U8(cmd.group_mask);
  w.U8(cmd.relative ? 1 : 0);
  if (v2) w.U8(cmd.linear ? 1 : 0);
  w.F32(cmd.x_m);
  w.F32(cmd.y_m);
  w.F32(cmd.z_m);
  w.F32(cmd.yaw_rad);
  w.F32(cmd.duration_s);
  p.size = static_cast<uint8_t>(w.size());
  return p;
}

StatusOr<RpytSetpoint> DecodeRpyt(const CrtpPacket& packet) {
  if (!packet.Is(CrtpPort::kRpyt, 0) || packet.size != 14) {
    return Status::InvalidArgument("packet", "not an RPYT setpoint: " + PacketToString(packet));
  }
  ByteReader r(packet.data.data(), packet.size);
  RpytSetpoint sp;
  sp.roll_deg = r.F32();
  sp.pitch_deg = r.F32();
  sp.yawrate_dps = r.F32();
  sp.thrust = r.U16();
  return sp;
}

CrtpPacket EncodeHlStop(uint8_t group_mask) {
  return MakePacket(CrtpHeader(CrtpPort::kHighLevel, 0),
                    {static_cast<uint8_t>(HlCommand::kStop), group_mask});
}

StatusOr<HlRequest> DecodeHlRequest(const CrtpPacket& packet) {
  if (!packet.Is(CrtpPort::kHighLevel, 0) || packet.size < 2) {
    return Status::InvalidArgument("packet", "not a high-level command: " + PacketToString(packet));
  }
  HlRequest req;
  req.command = static_cast<HlCommand>(packet.data[0]);
  ByteReader r(packet.data.data() + 1, packet.size - 1u);
  req.group_mask = r.U8();
  switch (req.command) {
    case HlCommand::kStop:
      if (packet.size != 2) break;
      return req;
    case HlCommand::kTakeOff2:
    case HlCommand::kLand2:
      if (packet.size != 15) break;
      req.take_off_land.group_mask = req.group_mask;
      req.take_off_land.height_m = r.F32();
      req.take_off_land.yaw_rad = r.F32();
      req.take_off_land.use_current_yaw = r.U8() != 0;
      req.take_off_land.duration_s = r.F32();
      return req;
    case HlCommand::kGoTo:
    case HlCommand::kGoTo2: {
      const bool v2 = req.command == HlCommand::kGoTo2;
      if (packet.size != (v2 ? 24 : 23)) break;
      req.go_to.group_mask = req.group_mask;
      req.go_to.relative = r.U8() != 0;
      req.go_to.linear = v2 && r.U8() != 0;
      req.go_to.x_m = r.F32();
      req.go_to.y_m = r.F32();
      req.go_to.z_m = r.F32();
      req.go_to.yaw_rad = r.F32();
      req.go_to.duration_s = r.F32();
      return req;
    }
    default:
      return Status::InvalidArgument(
          "packet", "unsupported high-level command " + std::to_string(packet.data[0]));
  }
  return Status::InvalidArgument("packet", "high-level command " + std::to_string(packet.data[0]) +
                                               " with wrong size " + std::to_string(packet.size));
}

CrtpPacket EncodeHlReply(const CrtpPacket& request, uint8_t error) {
  CrtpPacket p;
  p.header = CrtpHeader(CrtpPort::kHighLevel, 0, 0);
  for (size_t i = 0; i < 3; ++i) p.data[i] = i < request.size ? request.data[i] : 0;
  p.data[3] = error;
  p.size = 4;
  return p;
}

bool IsHlReplyTo(const CrtpPacket& reply, const CrtpPacket& request) {
  if (!reply.Is(CrtpPort::kHighLevel, 0) || reply.size != 4) return false;
  for (size_t i = 0; i < 3 && i < request.size; ++i) {
    if (reply.data[i] != request.data[i]) return false;
  }
  return true;
}

}  // namespace hw
