// The Crazyradio link's handling of what the dongle hands back (hw/radio_link.h): every bulk IN
// is a status byte (ACK, retries) and an ACK payload that carries the Crazyflie's downlink
// packet, with the safelink toggle bits. A fake dongle answers each transaction from the input:
// records [length byte][bytes]; the link is set up (safelink handshake included), then sends and
// polls until the input runs out.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>
#include <string>

#include "hw/crtp.h"
#include "hw/radio_link.h"
#include "hw/usb_device.h"
#include "tests/fuzz/fuzz_check.h"

namespace {

class ScriptedDongle : public hw::UsbDevice {
 public:
  ScriptedDongle(const uint8_t* data, size_t size, uint16_t bcd)
      : data_(data), size_(size), bcd_(bcd) {}

  hw::StatusOr<int> ControlTransfer(uint8_t, uint8_t, uint16_t, uint16_t, uint8_t*, uint16_t length,
                                    int) override {
    return static_cast<int>(length);
  }
  hw::StatusOr<int> BulkTransfer(uint8_t endpoint, uint8_t* data, int length, int) override {
    if (endpoint == hw::kRadioEndpointOut) return length;
    if (pos_ >= size_) return hw::Status::IoError("script ended");
    const size_t want = data_[pos_++];
    const size_t n = std::min({want, size_ - pos_, static_cast<size_t>(length)});
    std::memcpy(data, data_ + pos_, n);
    pos_ += n;
    return static_cast<int>(n);
  }
  uint16_t bcd_device() const override { return bcd_; }
  std::string serial() const override { return "E7E7E7E7E7"; }
  bool done() const { return pos_ >= size_; }

 private:
  const uint8_t* data_;
  size_t size_;
  size_t pos_ = 0;
  uint16_t bcd_;
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 2) return 0;
  const uint16_t bcd = static_cast<uint16_t>(data[0] << 8 | data[1]);
  auto dongle = std::make_unique<ScriptedDongle>(data + 2, size - 2, bcd);
  const ScriptedDongle* script = dongle.get();
  hw::RadioLinkConfig config;
  config.idle_backoff_ms = 0;  // no sleeping between polls: the script is the only clock
  config.lost_limit = 1000;
  hw::StatusOr<std::unique_ptr<hw::RadioLink>> link =
      hw::RadioLink::Open(std::move(dongle), hw::RadioUri{}, config);
  if (!link.ok()) return 0;
  const hw::CrtpPacket ping = hw::MakePacket(hw::CrtpHeader(hw::CrtpPort::kLink, 0), {0x00});
  for (int round = 0; round < 4096 && !script->done(); ++round) {
    if (round % 4 == 0 && !(*link)->Send(ping).ok()) break;
    hw::CrtpPacket packet;
    hw::StatusOr<bool> got = (*link)->Receive(0, &packet);
    if (!got.ok()) break;
    if (*got) FUZZ_CHECK(packet.size <= hw::kCrtpMaxData, "downlink packet size");
  }
  const float quality = (*link)->quality();
  FUZZ_CHECK(quality >= 0.0f && quality <= 1.0f, "link quality");
  return 0;
}
