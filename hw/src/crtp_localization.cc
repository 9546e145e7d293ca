#include "hw/crtp_localization.h"

#include "bytes.h"

namespace hw {
namespace {

constexpr uint8_t kExtPose = 8;  // 6:1 packet type

}  // namespace

CrtpPacket EncodeExternalPosition(const ExternalPosition& position) {
  CrtpPacket p;
  p.header = CrtpHeader(CrtpPort::kLocalization, 0);
  ByteWriter w(p.data.data(), kCrtpMaxData);
  w.F32(position.x_m);
  w.F32(position.y_m);
  w.F32(position.z_m);
  p.size = static_cast<uint8_t>(w.size());
  return p;
}

CrtpPacket EncodeExternalPose(const ExternalPose& pose) {
  CrtpPacket p;
  p.header = CrtpHeader(CrtpPort::kLocalization, 1);
  ByteWriter w(p.data.data(), kCrtpMaxData);
  w.U8(kExtPose);
  for (float v : {pose.x_m, pose.y_m, pose.z_m, pose.qx, pose.qy, pose.qz, pose.qw}) w.F32(v);
  p.size = static_cast<uint8_t>(w.size());
  return p;
}

StatusOr<ExternalPosition> DecodeExternalPosition(const CrtpPacket& packet) {
  if (!packet.Is(CrtpPort::kLocalization, 0) || packet.size != 12) {
    return Status::InvalidArgument("packet", "not an external position: " + PacketToString(packet));
  }
  ByteReader r(packet.data.data(), packet.size);
  ExternalPosition pos;
  pos.x_m = r.F32();
  pos.y_m = r.F32();
  pos.z_m = r.F32();
  return pos;
}

StatusOr<ExternalPose> DecodeExternalPose(const CrtpPacket& packet) {
  if (!packet.Is(CrtpPort::kLocalization, 1) || packet.size != 29 || packet.data[0] != kExtPose) {
    return Status::InvalidArgument("packet", "not an external pose: " + PacketToString(packet));
  }
  ByteReader r(packet.data.data() + 1, packet.size - 1u);
  ExternalPose pose;
  pose.x_m = r.F32();
  pose.y_m = r.F32();
  pose.z_m = r.F32();
  pose.qx = r.F32();
  pose.qy = r.F32();
  pose.qz = r.F32();
  pose.qw = r.F32();
  return pose;
}

}  // namespace hw
