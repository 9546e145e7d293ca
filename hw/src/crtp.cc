#include "hw/crtp.h"

#include <cstdio>

#include "bytes.h"

namespace hw {

StatusOr<CrtpPacket> MakePacket(uint8_t header, const uint8_t* data, size_t size) {
  if (size > kCrtpMaxData) {
    return Status::InvalidArgument(
        "packet", "CRTP data is " + std::to_string(size) + " bytes; at most 30 fit one packet");
  }
  CrtpPacket p;
  p.header = header;
  p.size = static_cast<uint8_t>(size);
  if (size > 0) std::memcpy(p.data.data(), data, size);
  return p;
}

CrtpPacket MakePacket(uint8_t header, std::initializer_list<uint8_t> data) {
  CrtpPacket p;
  p.header = header;
  for (uint8_t b : data) {
    if (p.size >= kCrtpMaxData) break;
    p.data[p.size++] = b;
  }
  return p;
}

size_t PacketToBytes(const CrtpPacket& packet, uint8_t* out) {
  out[0] = packet.header;
  const size_t n = packet.size <= kCrtpMaxData ? packet.size : kCrtpMaxData;
  std::memcpy(out + 1, packet.data.data(), n);
  return n + 1;
}

StatusOr<CrtpPacket> PacketFromBytes(const uint8_t* bytes, size_t size) {
  if (size == 0 || size > kCrtpMaxData + 1) {
    return Status::InvalidArgument("packet",
                                   "a CRTP packet is 1..31 bytes, got " + std::to_string(size));
  }
  return MakePacket(bytes[0], bytes + 1, size - 1);
}

bool SamePacket(const CrtpPacket& a, const CrtpPacket& b) {
  return a.header == b.header && a.size == b.size &&
         std::memcmp(a.data.data(), b.data.data(), a.size) == 0;
}

std::string PacketToString(const CrtpPacket& packet) {
  std::string s = std::to_string(packet.port()) + ":" + std::to_string(packet.channel()) + " [";
  char hex[4];
  for (size_t i = 0; i < packet.size; ++i) {
    std::snprintf(hex, sizeof(hex), i == 0 ? "%02X" : " %02X", packet.data[i]);
    s += hex;
  }
  return s + "]";
}

CrtpPacket EncodeProtocolVersionRequest() {
  return MakePacket(CrtpHeader(CrtpPort::kPlatform, 1), {0x00});
}

CrtpPacket EncodeProtocolVersionReply(int version) {
  CrtpPacket p;
  p.header = CrtpHeader(CrtpPort::kPlatform, 1, 0);
  ByteWriter w(p.data.data(), kCrtpMaxData);
  w.U8(0x00);
  w.U32(static_cast<uint32_t>(version));
  p.size = static_cast<uint8_t>(w.size());
  return p;
}

std::optional<int> DecodeProtocolVersionReply(const CrtpPacket& packet) {
  if (!packet.Is(CrtpPort::kPlatform, 1) || packet.size < 2 || packet.data[0] != 0x00) {
    return std::nullopt;
  }
  return packet.data[1];
}

CrtpPacket EncodeEchoPing(double timestamp_s) {
  CrtpPacket p;
  p.header = CrtpHeader(CrtpPort::kLink, 0);
  ByteWriter w(p.data.data(), kCrtpMaxData);
  w.U8(0x00);
  w.F64(timestamp_s);
  p.size = static_cast<uint8_t>(w.size());
  return p;
}

std::optional<double> DecodeEchoPing(const CrtpPacket& packet) {
  if (!packet.Is(CrtpPort::kLink, 0) || packet.size != 9 || packet.data[0] != 0x00) {
    return std::nullopt;
  }
  ByteReader r(packet.data.data() + 1, 8);
  return r.F64();
}

}  // namespace hw
