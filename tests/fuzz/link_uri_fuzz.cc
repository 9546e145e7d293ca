// The drone URIs a flight job names (hw/udp_link.h, hw/radio_link.h): "udp://HOST:PORT" and
// "radio://N/CH/RATE/ADDR[?rate_limit=N]", read when the job connects.
#include <cstddef>
#include <cstdint>
#include <string>

#include "hw/radio_link.h"
#include "hw/udp_link.h"
#include "tests/fuzz/fuzz_check.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string uri = fuzz::Text(data, size);
  if (hw::StatusOr<hw::UdpUri> udp = hw::ParseUdpUri(uri); udp.ok()) {
    FUZZ_CHECK(udp->port >= 1 && udp->port <= 65535, uri.c_str());
  }
  if (hw::StatusOr<hw::RadioUri> radio = hw::ParseRadioUri(uri); radio.ok()) {
    FUZZ_CHECK(radio->channel >= 0 && radio->channel <= 125, uri.c_str());
    FUZZ_CHECK(radio->data_rate >= 0 && radio->data_rate <= 2, uri.c_str());
    FUZZ_CHECK(radio->rate_limit_hz >= 0, uri.c_str());
  }
  return 0;
}
