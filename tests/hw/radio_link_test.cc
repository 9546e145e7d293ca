// The Crazyradio link against a fake USB device: the dongle set-up sequence (vendor requests in
// cflib's order, values from the URI), ACK/retry handling, polling with null packets, downlink
// packets from ACK payloads, link quality, safelink toggles, and the URI parser.
#include "hw/radio_link.h"

#include <deque>
#include <functional>
#include <vector>

#include <gtest/gtest.h>

#include "hw/crazyflie.h"
#include "hw/crtp_commander.h"
#include "tests/hw/hw_test_util.h"

namespace hw {
namespace {

using testing_util::Bytes;
using V = std::vector<uint8_t>;

// Records every call; answers bulk IN from `responder` (given the last OUT bytes), by default an
// ACK with no payload and no retries.
class FakeUsb : public UsbDevice {
 public:
  struct Control {
    uint8_t request_type, request;
    uint16_t value, index;
    V data;
  };
  explicit FakeUsb(uint16_t bcd = 0x0055) : bcd_(bcd) {}

  StatusOr<int> ControlTransfer(uint8_t request_type, uint8_t request, uint16_t value,
                                uint16_t index, uint8_t* data, uint16_t length,
                                int /*timeout_ms*/) override {
    controls->push_back({request_type, request, value, index, V(data, data + length)});
    return static_cast<int>(length);
  }
  StatusOr<int> BulkTransfer(uint8_t endpoint, uint8_t* data, int length,
                             int /*timeout_ms*/) override {
    if (endpoint == kRadioEndpointOut) {
      outs->push_back(V(data, data + length));
      return length;
    }
    EXPECT_EQ(endpoint, kRadioEndpointIn);
    EXPECT_EQ(length, 64);  // cflib reads 64
    const V in = responder ? responder(outs->back()) : V{0x01};
    std::copy(in.begin(), in.end(), data);
    return static_cast<int>(in.size());
  }
  uint16_t bcd_device() const override { return bcd_; }
  std::string serial() const override { return "E7E7E7E7E7"; }

  // Shared so the test can read them after the link took ownership of the device.
  std::shared_ptr<std::vector<Control>> controls = std::make_shared<std::vector<Control>>();
  std::shared_ptr<std::vector<V>> outs = std::make_shared<std::vector<V>>();
  std::function<V(const V& out)> responder;

 private:
  uint16_t bcd_;
};

RadioLinkConfig NoSafelink() {
  RadioLinkConfig c;
  c.safelink = false;
  return c;
}

struct Opened {
  std::unique_ptr<RadioLink> link;
  std::shared_ptr<std::vector<FakeUsb::Control>> controls;
  std::shared_ptr<std::vector<V>> outs;
};

Opened Open(const std::string& uri, std::unique_ptr<FakeUsb> usb,
            const RadioLinkConfig& config = NoSafelink()) {
  Opened o;
  o.controls = usb->controls;
  o.outs = usb->outs;
  StatusOr<RadioUri> parsed = ParseRadioUri(uri);
  EXPECT_TRUE(parsed.ok()) << parsed.status().ToString();
  StatusOr<std::unique_ptr<RadioLink>> link = RadioLink::Open(std::move(usb), *parsed, config);
  EXPECT_TRUE(link.ok()) << link.status().ToString();
  if (link.ok()) o.link = std::move(link).value();
  return o;
}

// (bRequest, wValue, data) of the control requests, all of which must be vendor OUT to index 0.
std::vector<std::tuple<int, int, V>> Requests(const std::vector<FakeUsb::Control>& controls) {
  std::vector<std::tuple<int, int, V>> out;
  for (const FakeUsb::Control& c : controls) {
    EXPECT_EQ(c.request_type, 0x40);
    EXPECT_EQ(c.index, 0);
    out.emplace_back(c.request, c.value, c.data);
  }
  return out;
}

const V kE7 = {0xE7, 0xE7, 0xE7, 0xE7, 0xE7};

TEST(RadioUriTest, PartsDefaultsAndErrors) {
  StatusOr<RadioUri> u = ParseRadioUri("radio://0/80/2M/E7E7E7E7E7");
  ASSERT_TRUE(u.ok());
  EXPECT_EQ(u->dongle, "0");
  EXPECT_EQ(u->channel, 80);
  EXPECT_EQ(u->data_rate, 2);
  EXPECT_EQ(V(u->address.begin(), u->address.end()), kE7);

  u = ParseRadioUri("radio://1/10/250K/E7E7E7E701?rate_limit=50");
  ASSERT_TRUE(u.ok());
  EXPECT_EQ(u->dongle, "1");
  EXPECT_EQ(u->channel, 10);
  EXPECT_EQ(u->data_rate, 0);
  EXPECT_EQ(V(u->address.begin(), u->address.end()), V({0xE7, 0xE7, 0xE7, 0xE7, 0x01}));
  EXPECT_EQ(u->rate_limit_hz, 50);

  u = ParseRadioUri("radio://0/5/1M/1");  // left-padded with zeros
  ASSERT_TRUE(u.ok());
  EXPECT_EQ(u->data_rate, 1);
  EXPECT_EQ(V(u->address.begin(), u->address.end()), V({0, 0, 0, 0, 0x01}));

  u = ParseRadioUri("radio://0");  // channel 2, 2M, E7 x 5
  ASSERT_TRUE(u.ok());
  EXPECT_EQ(u->channel, 2);
  EXPECT_EQ(u->data_rate, 2);
  EXPECT_EQ(V(u->address.begin(), u->address.end()), kE7);

  for (const char* bad : {"udp://0/80", "radio://", "radio://0/126", "radio://0/80/3M",
                          "radio://0/80/2M/E7E7E7E7E7E7", "radio://0/80/2M/XYZ",
                          "radio://0/80/2M/E7/extra", "radio://0/80?speed=1"}) {
    StatusOr<RadioUri> r = ParseRadioUri(bad);
    EXPECT_FALSE(r.ok()) << bad;
    if (!r.ok()) {
      EXPECT_EQ(r.status().field(), "uri") << bad;
    }
  }
}

TEST(RadioSetupTest, DefaultsInCflibOrderThenTheUrisSettings) {
  Opened o = Open("radio://0/80/250K/E7E7E7E701", std::make_unique<FakeUsb>(0x0055));
  ASSERT_NE(o.link, nullptr);
  const std::vector<std::tuple<int, int, V>> want = {
      {0x03, 2, {}},                                 // data rate 2M
      {0x01, 2, {}},                                 // channel 2
      {0x20, 0, {}},                                 // carrier off (fw >= 0.4)
      {0x02, 0, kE7},                                // address E7 x 5
      {0x04, 3, {}},                                 // power 0 dBm
      {0x06, 3, {}},                                 // ARC 3
      {0x05, 0xA0, {}},                              // ARD: wait for a 32-byte ACK payload
      {0x10, 1, {}},                                 // ACK on
      {0x01, 80, {}},                                // the URI: channel 80
      {0x03, 0, {}},                                 //          250K
      {0x02, 0, V({0xE7, 0xE7, 0xE7, 0xE7, 0x01})},  // and its address, in the order written
  };
  EXPECT_EQ(Requests(*o.controls), want);
  EXPECT_TRUE(o.outs->empty());  // no radio packet before the caller sends one
  EXPECT_EQ(o.link->uri(), "radio://0/80/250K/E7E7E7E701");
}

TEST(RadioSetupTest, UnchangedSettingsAreNotSentAgain) {
  Opened o = Open("radio://0/80/2M/E7E7E7E7E7", std::make_unique<FakeUsb>(0x0055));
  ASSERT_NE(o.link, nullptr);
  const std::vector<std::tuple<int, int, V>> want = {
      {0x03, 2, {}}, {0x01, 2, {}},    {0x20, 0, {}}, {0x02, 0, kE7}, {0x04, 3, {}},
      {0x06, 3, {}}, {0x05, 0xA0, {}}, {0x10, 1, {}}, {0x01, 80, {}}};
  EXPECT_EQ(Requests(*o.controls), want);
}

TEST(RadioSetupTest, OldDongleFirmware) {
  // 0.35: no carrier, ARC, ARD or ACK requests.
  Opened o = Open("radio://0/80/2M/E7E7E7E7E7", std::make_unique<FakeUsb>(0x0035));
  ASSERT_NE(o.link, nullptr);
  const std::vector<std::tuple<int, int, V>> want = {
      {0x03, 2, {}}, {0x01, 2, {}}, {0x02, 0, kE7}, {0x04, 3, {}}, {0x01, 80, {}}};
  EXPECT_EQ(Requests(*o.controls), want);
  EXPECT_FLOAT_EQ(RadioLink::DongleVersion(0x0055), 0.55f);
  EXPECT_FLOAT_EQ(RadioLink::DongleVersion(0x0100), 1.0f);

  // Below 0.3 the dongle is refused.
  StatusOr<RadioUri> uri = ParseRadioUri("radio://0/80");
  StatusOr<std::unique_ptr<RadioLink>> old =
      RadioLink::Open(std::make_unique<FakeUsb>(0x0020), *uri, NoSafelink());
  ASSERT_FALSE(old.ok());
  EXPECT_EQ(old.status().code(), engine::StatusCode::kFailedPrecondition);
}

TEST(RadioTransferTest, RetriesUntilAckedAndCountsQuality) {
  auto usb = std::make_unique<FakeUsb>();
  int n = 0;
  usb->responder = [&n](const V&) {
    ++n;
    return n <= 2 ? V{0x00} : V{0x31};  // two without ACK, then ACK after 3 retransmissions
  };
  Opened o = Open("radio://0/80/2M/E7E7E7E7E7", std::move(usb));
  ASSERT_NE(o.link, nullptr);
  const CrtpPacket stop = EncodeStopSetpoint();
  ASSERT_OK(o.link->Send(stop));
  ASSERT_EQ(o.outs->size(), 3u);
  for (const V& out : *o.outs) EXPECT_EQ(out, V({0x7C, 0x00}));  // the same bytes each time
  // Scores: 0, 0, 10 - 3 = 7, out of 10 each.
  EXPECT_NEAR(o.link->quality(), 7.0f / 30.0f, 1e-6f);
  const RadioStats s = o.link->stats();
  EXPECT_EQ(s.transactions, 3u);
  EXPECT_EQ(s.acked, 1u);
  EXPECT_EQ(s.consecutive_lost, 0);
}

TEST(RadioTransferTest, GivesUpAndReportsTooManyLost) {
  auto usb = std::make_unique<FakeUsb>();
  usb->responder = [](const V&) { return V{}; };  // the IN transfer times out: nothing at all
  RadioLinkConfig config = NoSafelink();
  config.attempts_per_packet = 4;
  config.lost_limit = 10;
  Opened o = Open("radio://0/80", std::move(usb), config);
  ASSERT_NE(o.link, nullptr);
  Status s = o.link->Send(EncodeStopSetpoint());
  EXPECT_EQ(s.code(), engine::StatusCode::kIoError);
  EXPECT_NE(s.message().find("not acknowledged after 4 attempts"), std::string::npos)
      << s.message();
  EXPECT_EQ(o.outs->size(), 4u);
  s = o.link->Send(EncodeStopSetpoint());
  s = o.link->Send(EncodeStopSetpoint());  // 10 lost in a row within this one
  EXPECT_NE(s.message().find("too many packets lost"), std::string::npos) << s.message();
  EXPECT_EQ(o.link->quality(), 0.0f);
}

TEST(RadioTransferTest, PollsWithNullPacketsAndReadsAckPayloads) {
  auto usb = std::make_unique<FakeUsb>();
  int polls = 0;
  usb->responder = [&polls](const V& out) {
    if (out == V{0xFF}) ++polls;
    if (polls == 1) return V{0x01, 0xF3};              // a null packet from the CF: dropped
    if (polls == 2) return V{0x01, 0xFF, 0x01, 0x2A};  // null carrying RSSI 42: dropped
    if (polls == 3) return V{0x11, 0x52, 0x01, 0x02, 0x03, 0x04, 0x05};  // log data, 1 retry
    return V{0x01};
  };
  Opened o = Open("radio://0/80", std::move(usb));
  ASSERT_NE(o.link, nullptr);
  CrtpPacket p;
  StatusOr<bool> got = o.link->Receive(500, &p);
  ASSERT_TRUE(got.ok()) << got.status().ToString();
  ASSERT_TRUE(*got);
  EXPECT_EQ(Bytes(p), V({0x52, 0x01, 0x02, 0x03, 0x04, 0x05}));
  EXPECT_EQ(polls, 3);
  for (const V& out : *o.outs) EXPECT_EQ(out, V{0xFF});  // only null packets went up
  EXPECT_EQ(o.link->stats().rssi, 42);
  EXPECT_NEAR(o.link->quality(), (10 + 10 + 9) / 30.0f, 1e-6f);
  // Nothing more: a timeout, not an error.
  got = o.link->Receive(20, &p);
  ASSERT_TRUE(got.ok());
  EXPECT_FALSE(*got);
}

TEST(RadioTransferTest, SafelinkTogglesAndDropsDuplicates) {
  auto usb = std::make_unique<FakeUsb>();
  int downlink = 0;
  usb->responder = [&downlink](const V& out) {
    if (out == V({0xFF, 0x05, 0x01})) return V{0x01, 0xFF, 0x05, 0x01};  // safelink accepted
    // Downlink: a packet with toggle bit 0, then the same again (a resend), then with bit 1.
    ++downlink;
    if (downlink == 1) return V{0x01, 0x50, 0xAA};
    if (downlink == 2) return V{0x01, 0x50, 0xAA};
    if (downlink == 3) return V{0x01, 0x54, 0xBB};
    return V{0x01};
  };
  RadioLinkConfig config;
  config.safelink = true;
  Opened o = Open("radio://0/80", std::move(usb), config);
  ASSERT_NE(o.link, nullptr);
  EXPECT_TRUE(o.link->stats().safelink);
  EXPECT_FALSE(o.link->lossy());
  ASSERT_OK(o.link->Send(EncodeStopSetpoint()));  // up 0, down 0: 0x7C -> 0x70
  CrtpPacket a, b;
  ASSERT_TRUE(*o.link->Receive(200, &a));
  ASSERT_TRUE(*o.link->Receive(200, &b));
  EXPECT_EQ(a.data[0], 0xAA);
  EXPECT_EQ(b.data[0], 0xBB);  // the duplicate 0xAA was dropped
  // The stop's ACK carried 0xAA (bit 0 = down 0: accepted, down -> 1); the first poll's ACK
  // carried it again (bit 0 != down: a resend, dropped); the second poll's brought 0xBB.
  ASSERT_EQ(o.outs->size(), 4u);
  EXPECT_EQ((*o.outs)[0], V({0xFF, 0x05, 0x01}));
  EXPECT_EQ((*o.outs)[1], V({0x70, 0x00}));  // stop setpoint 0x7C with up = 0, down = 0
  EXPECT_EQ((*o.outs)[2], V({0xFF}));        // null poll, up = 1, down = 1
  EXPECT_EQ((*o.outs)[3], V({0xF7}));        // null poll, up = 0, down = 1
}

TEST(RadioOpenTest, NoDongleIsAClearErrorNotACrash) {
  StatusOr<std::unique_ptr<Drone>> drone = OpenCrazyflie("radio://0/80/2M/E7E7E7E7E7");
  ASSERT_FALSE(drone.ok());
  EXPECT_TRUE(drone.status().code() == engine::StatusCode::kNotFound ||
              drone.status().code() == engine::StatusCode::kIoError)
      << drone.status().ToString();
  EXPECT_NE(drone.status().message().find("crazyradio"), std::string::npos)
      << drone.status().ToString();
  EXPECT_EQ(OpenCrazyflie("tcp://1.2.3.4:5").status().field(), "uri");
}

}  // namespace
}  // namespace hw
