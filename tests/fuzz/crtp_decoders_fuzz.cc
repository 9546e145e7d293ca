// Every CRTP decoder (hw/crtp*.h) on one packet from the wire, as the client reads what the
// Crazyflie (or a simulator on UDP) sends and the emulator reads what a ground station sends.
// The first input byte is the wire header, the rest its data; decoders that take more than a
// packet (log values by type list, param values by type byte) get their types from the data.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "hw/crtp.h"
#include "hw/crtp_commander.h"
#include "hw/crtp_localization.h"
#include "hw/crtp_log.h"
#include "hw/crtp_param.h"
#include "hw/crtp_supervisor.h"
#include "hw/crtp_toc.h"
#include "tests/fuzz/fuzz_check.h"

namespace {

void DecodeTocs(const hw::CrtpPacket& packet) {
  for (hw::CrtpPort port : {hw::CrtpPort::kLog, hw::CrtpPort::kParam}) {
    (void)hw::DecodeTocInfo(port, packet);
    hw::StatusOr<std::optional<hw::TocItem>> item = hw::DecodeTocItem(port, packet);
    if (item.ok() && item->has_value()) {
      // An item that decodes fits a packet again (the emulator sends such items).
      hw::StatusOr<hw::CrtpPacket> encoded = hw::EncodeTocItem(port, **item);
      FUZZ_CHECK(encoded.ok(), encoded.status().ToString().c_str());
    }
  }
}

void DecodeLog(const hw::CrtpPacket& packet) {
  (void)hw::DecodeLogControlRequest(packet);
  (void)hw::DecodeLogControlReply(packet);
  hw::StatusOr<hw::LogData> log = hw::DecodeLogData(packet);
  if (!log.ok()) return;
  // The block's types as the client would have asked for them: taken from the values
  // themselves, so every type and every length mismatch is tried.
  std::vector<hw::LogType> types;
  for (size_t i = 0; i < log->values_size && types.size() < hw::kLogMaxBlockBytes; ++i) {
    types.push_back(static_cast<hw::LogType>(log->values[i] % 9));
  }
  for (size_t n = 0; n <= types.size(); ++n) {
    std::vector<hw::LogType> prefix(types.begin(), types.begin() + static_cast<ptrdiff_t>(n));
    double out[hw::kLogMaxBlockBytes];
    (void)hw::DecodeLogValues(prefix, log->values.data(), log->values_size, out);
  }
}

void DecodeParams(const hw::CrtpPacket& packet) {
  for (auto decode : {hw::DecodeParamReadReply, hw::DecodeParamWrite}) {
    hw::StatusOr<hw::ParamMessage> m = decode(packet);
    if (!m.ok()) continue;
    FUZZ_CHECK(m->value_size <= m->value.size(), "param value size");
    for (int type = 0; type < 16; ++type) {
      (void)hw::DecodeParamValue(static_cast<uint8_t>(type), m->value.data(), m->value_size);
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  hw::StatusOr<hw::CrtpPacket> packet = hw::PacketFromBytes(data, size);
  if (!packet.ok()) return 0;
  FUZZ_CHECK(packet->size <= hw::kCrtpMaxData, "packet size");
  uint8_t wire[hw::kCrtpMaxData + 1];
  FUZZ_CHECK(hw::PacketToBytes(*packet, wire) == size, "packet round trip");
  (void)hw::PacketToString(*packet);

  (void)hw::DecodeProtocolVersionReply(*packet);
  (void)hw::DecodeEchoPing(*packet);
  (void)hw::DecodeRpyt(*packet);
  (void)hw::DecodeGenericSetpoint(*packet);
  (void)hw::DecodeNotifySetpointsStop(*packet);
  if (hw::StatusOr<hw::HlRequest> hl = hw::DecodeHlRequest(*packet); hl.ok()) {
    (void)hw::EncodeHlReply(*packet, 0);
  }
  (void)hw::DecodeExternalPosition(*packet);
  (void)hw::DecodeExternalPose(*packet);
  (void)hw::DecodeSupervisorBitfieldReply(*packet);
  (void)hw::DecodeSupervisorRequest(*packet);
  DecodeTocs(*packet);
  DecodeLog(*packet);
  DecodeParams(*packet);
  return 0;
}
