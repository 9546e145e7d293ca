#include "hw/crtp_toc.h"

#include "bytes.h"

namespace hw {
namespace {

constexpr uint8_t kCmdItemV2 = 0x02;
constexpr uint8_t kCmdInfoV2 = 0x03;

}  // namespace

CrtpPacket EncodeTocInfoRequest(CrtpPort port) {
  return MakePacket(CrtpHeader(port, 0), {kCmdInfoV2});
}

CrtpPacket EncodeTocItemRequest(CrtpPort port, uint16_t id) {
  return MakePacket(CrtpHeader(port, 0),
                    {kCmdItemV2, static_cast<uint8_t>(id), static_cast<uint8_t>(id >> 8)});
}

CrtpPacket EncodeTocInfo(CrtpPort port, const TocInfo& info) {
  CrtpPacket p;
  p.header = CrtpHeader(port, 0, 0);
  ByteWriter w(p.data.data(), kCrtpMaxData);
  w.U8(kCmdInfoV2);
  w.U16(info.count);
  w.U32(info.crc);
  if (port == CrtpPort::kLog) {
    w.U8(info.max_blocks);
    w.U8(info.max_ops);
  }
  p.size = static_cast<uint8_t>(w.size());
  return p;
}

StatusOr<TocInfo> DecodeTocInfo(CrtpPort port, const CrtpPacket& packet) {
  const size_t want = port == CrtpPort::kLog ? 9 : 7;
  if (!packet.Is(port, 0) || packet.size < want || packet.data[0] != kCmdInfoV2) {
    return Status::InvalidArgument("packet", "not a TOC info reply: " + PacketToString(packet));
  }
  ByteReader r(packet.data.data() + 1, packet.size - 1u);
  TocInfo info;
  info.count = r.U16();
  info.crc = r.U32();
  if (port == CrtpPort::kLog) {
    info.max_blocks = r.U8();
    info.max_ops = r.U8();
  }
  return info;
}

StatusOr<CrtpPacket> EncodeTocItem(CrtpPort port, const TocItem& item) {
  CrtpPacket p;
  p.header = CrtpHeader(port, 0, 0);
  ByteWriter w(p.data.data(), kCrtpMaxData);
  w.U8(kCmdItemV2);
  w.U16(item.id);
  w.U8(item.type_byte);
  w.CString(item.group);
  w.CString(item.name);
  if (w.overflow()) {
    return Status::InvalidArgument("name",
                                   "TOC item " + item.full_name() + " does not fit a packet");
  }
  p.size = static_cast<uint8_t>(w.size());
  return p;
}

CrtpPacket EncodeTocItemOutOfRange(CrtpPort port) {
  return MakePacket(CrtpHeader(port, 0, 0), {kCmdItemV2});
}

StatusOr<std::optional<TocItem>> DecodeTocItem(CrtpPort port, const CrtpPacket& packet) {
  if (!packet.Is(port, 0) || packet.size < 1 || packet.data[0] != kCmdItemV2) {
    return Status::InvalidArgument("packet", "not a TOC item reply: " + PacketToString(packet));
  }
  if (packet.size == 1) return std::optional<TocItem>();
  ByteReader r(packet.data.data() + 1, packet.size - 1u);
  TocItem item;
  item.id = r.U16();
  item.type_byte = r.U8();
  item.group = r.CString();
  item.name = r.CString();
  if (r.short_read()) {
    return Status::InvalidArgument("packet", "truncated TOC item: " + PacketToString(packet));
  }
  return std::optional<TocItem>(std::move(item));
}

const TocItem* Toc::Find(const std::string& full_name) const {
  for (const TocItem& item : items) {
    if (item.full_name() == full_name) return &item;
  }
  return nullptr;
}

}  // namespace hw
