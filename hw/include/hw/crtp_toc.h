// Table of contents (TOC) of the log and param subsystems, V2 commands with u16 ids (protocol
// >= 4). Both ports share the layout on channel 0: GET_INFO_V2 [03] and GET_ITEM_V2 [02, id]
// -> [02, id u16, type byte, group\0, name\0] (1 byte [02] when the id is out of range).
// The log info reply also carries the block limits. Thread-safe: values and pure functions.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "hw/crtp.h"

namespace hw {

struct TocInfo {
  uint16_t count = 0;
  uint32_t crc = 0;        // the TOC's identity: same CRC, same items (cache key)
  uint8_t max_blocks = 0;  // log only (16 in fw)
  uint8_t max_ops = 0;     // log only: variables over all blocks (128 in fw)
};

struct TocItem {
  uint16_t id = 0;
  uint8_t type_byte = 0;  // log: LogType; param: type code | flags (see crtp_param.h)
  std::string group;
  std::string name;
  std::string full_name() const { return group + "." + name; }
};

// Requests (port = kLog or kParam).
CrtpPacket EncodeTocInfoRequest(CrtpPort port);
CrtpPacket EncodeTocItemRequest(CrtpPort port, uint16_t id);

// Replies. DecodeTocInfo needs 9 bytes on the log port and 7 on the param port.
CrtpPacket EncodeTocInfo(CrtpPort port, const TocInfo& info);
StatusOr<TocInfo> DecodeTocInfo(CrtpPort port, const CrtpPacket& packet);
// InvalidArgument when group + name do not fit one packet (26 bytes with both NULs).
StatusOr<CrtpPacket> EncodeTocItem(CrtpPort port, const TocItem& item);
CrtpPacket EncodeTocItemOutOfRange(CrtpPort port);
// The item; nullopt for the 1-byte out-of-range reply; InvalidArgument for anything else.
StatusOr<std::optional<TocItem>> DecodeTocItem(CrtpPort port, const CrtpPacket& packet);

// A downloaded TOC, looked up by "group.name".
struct Toc {
  TocInfo info;
  std::vector<TocItem> items;  // by id: items[i].id == i

  const TocItem* Find(const std::string& full_name) const;
};

}  // namespace hw
