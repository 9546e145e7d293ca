// RadioLink: CRTP through a Crazyradio PA. The dongle is the radio master: every transaction is
// one bulk OUT (1..32 bytes) and one bulk IN whose first byte is a status (bit 0 ACK, bits 4..7
// retransmissions used) followed by the ACK payload, which is the only way a downlink packet
// travels. So the link polls with null packets when it has nothing to send. Safelink (toggle
// bits in the header) makes delivery loss-free and duplicate-free when the firmware supports
// it. Thread-safety: as Link.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <string>

#include "hw/link.h"
#include "hw/usb_device.h"

namespace hw {

// radio://DONGLE/CHANNEL/RATE/ADDRESS[?rate_limit=N]
struct RadioUri {
  std::string dongle = "0";  // enumeration index, or a serial number (>= 10 chars or non-digits)
  int channel = 2;           // 0..125, 2400 + channel MHz (missing -> 2)
  int data_rate = 2;         // 0 = 250K, 1 = 1M, 2 = 2M (missing -> 2)
  std::array<uint8_t, 5> address{0xE7, 0xE7, 0xE7, 0xE7, 0xE7};  // in the order written
  int rate_limit_hz = 0;  // > 0: at most this many radio transactions per second
};
// InvalidArgument (field "uri") for anything malformed.
StatusOr<RadioUri> ParseRadioUri(const std::string& uri);

// Dongle vendor requests (bRequest).
enum class RadioRequest : uint8_t {
  kSetChannel = 0x01,
  kSetAddress = 0x02,
  kSetDataRate = 0x03,
  kSetPower = 0x04,
  kSetArd = 0x05,
  kSetArc = 0x06,
  kAckEnable = 0x10,
  kSetContCarrier = 0x20,
};

struct RadioLinkConfig {
  int control_timeout_ms = 1000;  // every control transfer (as cflib)
  int bulk_timeout_ms = 250;      // one OUT or IN bulk transfer
  int power = 3;                  // 0 dBm
  int arc = 3;                    // dongle retransmissions per packet
  uint8_t ard = 0x80 | 32;        // wait for an ACK payload of up to 32 bytes
  bool safelink = true;           // try to enable; falls back when the firmware does not answer
  int attempts_per_packet = 10;   // un-ACKed transactions before Send gives up on one packet
  int lost_limit = 100;           // consecutive un-ACKed transactions = "too many packets lost"
  int idle_streak = 10;           // more empty ACKs in a row than this: back off between polls
  int idle_backoff_ms = 10;
};

struct RadioStats {
  uint64_t transactions = 0;
  uint64_t acked = 0;
  uint64_t retries = 0;  // retransmissions reported by the dongle, summed
  int consecutive_lost = 0;
  int rssi = -1;          // last uplink RSSI from the Crazyflie (-dBm, unconfirmed unit)
  bool safelink = false;  // safelink is active
};

class RadioLink : public Link {
 public:
  // Runs the dongle set-up on `device` (cflib's order: data rate 2M, channel 2, carrier off,
  // address E7x5, power, ARC, ARD, ACK on; the version-gated ones only for dongle fw >= 0.4),
  // then the URI's channel, data rate and address where they differ, then tries safelink.
  // FailedPrecondition when the dongle firmware is older than 0.3; IoError from USB.
  static StatusOr<std::unique_ptr<RadioLink>> Open(std::unique_ptr<UsbDevice> device,
                                                   const RadioUri& uri,
                                                   const RadioLinkConfig& config = {});
  ~RadioLink() override;
  RadioLink(const RadioLink&) = delete;
  RadioLink& operator=(const RadioLink&) = delete;

  std::string uri() const override { return uri_text_; }
  Status Send(const CrtpPacket& packet) override;
  StatusOr<bool> Receive(int timeout_ms, CrtpPacket* out) override;
  // Mean over the last 100 transactions of (10 - retries) / 10 for an ACK and 0 without one. (cflib
  // averages over ACKs only; counting lost packets as 0 makes a dead link read 0.)
  float quality() const override { return quality_.load(); }
  bool lossy() const override { return !safelink_.load(); }
  void Close() override;

  RadioStats stats() const;
  // "0.55" from bcdDevice 0x0055.
  static float DongleVersion(uint16_t bcd_device);

 private:
  struct Ack {
    bool acked = false;
    int retries = 0;
    uint8_t payload[33];
    size_t payload_size = 0;
  };
  RadioLink(std::unique_ptr<UsbDevice> device, const RadioUri& uri, const RadioLinkConfig& config);
  Status Control(RadioRequest request, uint16_t value, const uint8_t* data, uint16_t size);
  Status SetUp();
  Status EnableSafelink();
  // One OUT + IN transaction with `bytes` as they are.
  StatusOr<Ack> Transact(const uint8_t* bytes, size_t size);
  // One transaction of `packet` with the safelink bits; queues a downlink packet in the ACK.
  StatusOr<bool> TransactPacket(const CrtpPacket& packet);
  void HandleAckPayload(const Ack& ack);
  void RecordQuality(bool acked, int retries);

  std::unique_ptr<UsbDevice> device_;
  RadioUri uri_;
  std::string uri_text_;
  RadioLinkConfig config_;
  float dongle_version_ = 0.0f;
  // The dongle's current settings, so unchanged ones are not sent again.
  int channel_ = -1, data_rate_ = -1;
  std::array<uint8_t, 5> address_{};
  bool address_known_ = false;
  // Safelink toggle bits.
  int up_ = 0, down_ = 0;
  int empty_streak_ = 0;
  double last_transaction_s_ = 0.0;
  std::deque<CrtpPacket> rx_;
  std::array<uint8_t, 100> scores_{};  // per transaction: 0..10
  size_t n_scores_ = 0, next_score_ = 0;
  unsigned score_sum_ = 0;
  std::atomic<float> quality_{0.0f};
  std::atomic<bool> safelink_{false};
  mutable std::mutex stats_mutex_;
  RadioStats stats_;  // GUARDED_BY(stats_mutex_) for readers on other threads
};

// Opens the dongle named in the URI through libusb, then RadioLink::Open.
StatusOr<std::unique_ptr<Link>> OpenRadioLink(const std::string& uri,
                                              const RadioLinkConfig& config = {});

}  // namespace hw
