// The Crazyflie emulator's packet handling (hw/src/fake_firmware.h): what `artiqn
// fake-crazyflie` does with every UDP datagram a ground station sends, in any order, with the
// flight model stepped between them. The input is a list of records [gap byte][length byte]
// [packet bytes]: the gap advances the clock in 5 ms ticks (so watchdogs, log periods and the
// flight model all run), the packet goes through PacketFromBytes as a datagram would.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "engine/env/env_config.h"
#include "engine/env/scenario.h"
#include "fake_firmware.h"
#include "hw/crtp.h"
#include "hw/fake_crazyflie.h"
#include "tests/fuzz/fuzz_check.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  // Built once: the world is the same for every input, and MakeRepresentativeWorld is not cheap.
  static const engine::World world = engine::MakeRepresentativeWorld(engine::PresetPaper());
  hw::FakeCrazyflieConfig config;
  // The first byte picks the protocol generation: setpoint ids and the supervisor's port move.
  if (size > 0) config.protocol_version = 4 + data[0] % 10;
  hw::FakeFirmware firmware(world, config, /*now_s=*/0.0);
  std::vector<hw::CrtpPacket> out;
  double now_s = 0.0;
  size_t pos = size > 0 ? 1 : 0;
  while (pos + 2 <= size) {
    now_s += 0.005 * data[pos];
    const size_t length = data[pos + 1];
    pos += 2;
    const size_t n = length < size - pos ? length : size - pos;
    firmware.Step(now_s, &out);
    if (hw::StatusOr<hw::CrtpPacket> packet = hw::PacketFromBytes(data + pos, n); packet.ok()) {
      firmware.Handle(*packet, now_s, &out);
    }
    pos += n;
    for (const hw::CrtpPacket& reply : out) {
      FUZZ_CHECK(reply.size <= hw::kCrtpMaxData, "reply size");
    }
    out.clear();
  }
  (void)firmware.state(now_s);
  return 0;
}
