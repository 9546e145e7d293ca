#include "hw/radio_link.h"

#include <chrono>
#include <cstdio>
#include <cstring>
#include <thread>

namespace hw {
namespace {

double NowS() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

constexpr uint8_t kSafelinkEnable[3] = {0xFF, 0x05, 0x01};
constexpr int kSafelinkTries = 10;

std::string UriText(const RadioUri& u) {
  static const char* kRates[] = {"250K", "1M", "2M"};
  char addr[11];
  std::snprintf(addr, sizeof(addr), "%02X%02X%02X%02X%02X", u.address[0], u.address[1],
                u.address[2], u.address[3], u.address[4]);
  std::string s = "radio://" + u.dongle + "/" + std::to_string(u.channel) + "/" +
                  kRates[u.data_rate >= 0 && u.data_rate <= 2 ? u.data_rate : 2] + "/" + addr;
  if (u.rate_limit_hz > 0) s += "?rate_limit=" + std::to_string(u.rate_limit_hz);
  return s;
}

}  // namespace

float RadioLink::DongleVersion(uint16_t bcd_device) {
  char text[16];
  std::snprintf(text, sizeof(text), "%x.%x", bcd_device >> 8, bcd_device & 0xFF);
  return std::strtof(text, nullptr);
}

RadioLink::RadioLink(std::unique_ptr<UsbDevice> device, const RadioUri& uri,
                     const RadioLinkConfig& config)
    : device_(std::move(device)), uri_(uri), uri_text_(UriText(uri)), config_(config) {}

RadioLink::~RadioLink() { RadioLink::Close(); }

StatusOr<std::unique_ptr<RadioLink>> RadioLink::Open(std::unique_ptr<UsbDevice> device,
                                                     const RadioUri& uri,
                                                     const RadioLinkConfig& config) {
  if (device == nullptr) return Status::InvalidArgument("device", "no USB device");
  std::unique_ptr<RadioLink> link(new RadioLink(std::move(device), uri, config));
  ENGINE_RETURN_IF_ERROR(link->SetUp());
  if (config.safelink) ENGINE_RETURN_IF_ERROR(link->EnableSafelink());
  return link;
}

Status RadioLink::Control(RadioRequest request, uint16_t value, const uint8_t* data,
                          uint16_t size) {
  if (device_ == nullptr) return Status::IoError("crazyradio: link closed");
  uint8_t buf[8] = {0};
  if (size > sizeof(buf)) return Status::Internal("crazyradio: control data too long");
  if (size > 0) std::memcpy(buf, data, size);
  StatusOr<int> n =
      device_->ControlTransfer(kUsbVendorOut, static_cast<uint8_t>(request), value, 0,
                               size > 0 ? buf : nullptr, size, config_.control_timeout_ms);
  if (!n.ok()) return n.status();
  return Status::Ok();
}

Status RadioLink::SetUp() {
  dongle_version_ = DongleVersion(device_->bcd_device());
  if (dongle_version_ < 0.3f) {
    char v[16];
    std::snprintf(v, sizeof(v), "%.2f", static_cast<double>(dongle_version_));
    return Status::FailedPrecondition(std::string("crazyradio: dongle firmware ") + v +
                                      " is too old (need >= 0.3; update the Crazyradio)");
  }
  const bool modern = dongle_version_ >= 0.4f;
  const std::array<uint8_t, 5> default_address{0xE7, 0xE7, 0xE7, 0xE7, 0xE7};
  // Defaults first, in cflib's order, so the dongle is in a known state whatever ran before.
  ENGINE_RETURN_IF_ERROR(Control(RadioRequest::kSetDataRate, 2, nullptr, 0));
  data_rate_ = 2;
  ENGINE_RETURN_IF_ERROR(Control(RadioRequest::kSetChannel, 2, nullptr, 0));
  channel_ = 2;
  if (modern) ENGINE_RETURN_IF_ERROR(Control(RadioRequest::kSetContCarrier, 0, nullptr, 0));
  ENGINE_RETURN_IF_ERROR(Control(RadioRequest::kSetAddress, 0, default_address.data(), 5));
  address_ = default_address;
  address_known_ = true;
  ENGINE_RETURN_IF_ERROR(
      Control(RadioRequest::kSetPower, static_cast<uint16_t>(config_.power), nullptr, 0));
  if (modern) {
    ENGINE_RETURN_IF_ERROR(
        Control(RadioRequest::kSetArc, static_cast<uint16_t>(config_.arc), nullptr, 0));
    ENGINE_RETURN_IF_ERROR(Control(RadioRequest::kSetArd, config_.ard, nullptr, 0));
    ENGINE_RETURN_IF_ERROR(Control(RadioRequest::kAckEnable, 1, nullptr, 0));
  }
  // Then the URI's settings, each only when it differs from what the dongle has.
  if (uri_.channel != channel_) {
    ENGINE_RETURN_IF_ERROR(
        Control(RadioRequest::kSetChannel, static_cast<uint16_t>(uri_.channel), nullptr, 0));
    channel_ = uri_.channel;
  }
  if (uri_.data_rate != data_rate_) {
    ENGINE_RETURN_IF_ERROR(
        Control(RadioRequest::kSetDataRate, static_cast<uint16_t>(uri_.data_rate), nullptr, 0));
    data_rate_ = uri_.data_rate;
  }
  if (!address_known_ || uri_.address != address_) {
    ENGINE_RETURN_IF_ERROR(Control(RadioRequest::kSetAddress, 0, uri_.address.data(), 5));
    address_ = uri_.address;
  }
  return Status::Ok();
}

Status RadioLink::EnableSafelink() {
  for (int i = 0; i < kSafelinkTries; ++i) {
    StatusOr<Ack> ack = Transact(kSafelinkEnable, sizeof(kSafelinkEnable));
    if (!ack.ok()) return ack.status();
    if (ack->acked && ack->payload_size == 3 &&
        std::memcmp(ack->payload, kSafelinkEnable, 3) == 0) {
      up_ = down_ = 0;
      safelink_ = true;
      std::lock_guard<std::mutex> lock(stats_mutex_);
      stats_.safelink = true;
      return Status::Ok();
    }
  }
  return Status::Ok();  // firmware without safelink, or not in range yet: plain link, resends on
}

StatusOr<RadioLink::Ack> RadioLink::Transact(const uint8_t* bytes, size_t size) {
  if (device_ == nullptr) return Status::IoError("crazyradio: link closed");
  if (uri_.rate_limit_hz > 0) {
    const double gap_s = 1.0 / uri_.rate_limit_hz - (NowS() - last_transaction_s_);
    if (gap_s > 0) std::this_thread::sleep_for(std::chrono::duration<double>(gap_s));
  }
  last_transaction_s_ = NowS();
  uint8_t out[32];
  const size_t n_out = size <= sizeof(out) ? size : sizeof(out);
  std::memcpy(out, bytes, n_out);
  StatusOr<int> sent = device_->BulkTransfer(kRadioEndpointOut, out, static_cast<int>(n_out),
                                             config_.bulk_timeout_ms);
  if (!sent.ok()) return sent.status();
  if (*sent != static_cast<int>(n_out)) {
    return Status::IoError("crazyradio: the dongle took " + std::to_string(*sent) + " of " +
                           std::to_string(n_out) + " bytes");
  }
  uint8_t in[64];
  StatusOr<int> got =
      device_->BulkTransfer(kRadioEndpointIn, in, sizeof(in), config_.bulk_timeout_ms);
  if (!got.ok()) return got.status();
  Ack ack;
  if (*got >= 1 && (in[0] & 0x01) != 0) {
    ack.acked = true;
    ack.retries = in[0] >> 4;
    ack.payload_size = static_cast<size_t>(*got - 1) <= 32 ? static_cast<size_t>(*got - 1) : 32;
    std::memcpy(ack.payload, in + 1, ack.payload_size);
  } else {
    ack.retries = config_.arc;  // no ACK: every retransmission was used, payload empty
  }
  RecordQuality(ack.acked, ack.retries);
  std::lock_guard<std::mutex> lock(stats_mutex_);
  ++stats_.transactions;
  stats_.retries += static_cast<uint64_t>(ack.retries);
  if (ack.acked) {
    ++stats_.acked;
    stats_.consecutive_lost = 0;
  } else {
    ++stats_.consecutive_lost;
  }
  return ack;
}

void RadioLink::RecordQuality(bool acked, int retries) {
  const int clamped = retries < 0 ? 0 : (retries > 10 ? 10 : retries);
  const uint8_t score = acked ? static_cast<uint8_t>(10 - clamped) : 0;
  if (n_scores_ == scores_.size()) {
    score_sum_ -= scores_[next_score_];
  } else {
    ++n_scores_;
  }
  scores_[next_score_] = score;
  score_sum_ += score;
  next_score_ = (next_score_ + 1) % scores_.size();
  quality_ = static_cast<float>(score_sum_) / (10.0f * static_cast<float>(n_scores_));
}

StatusOr<bool> RadioLink::TransactPacket(const CrtpPacket& packet) {
  uint8_t bytes[kCrtpMaxData + 1];
  const size_t n = PacketToBytes(packet, bytes);
  const bool safelink = safelink_.load();
  if (safelink) {
    bytes[0] = static_cast<uint8_t>((bytes[0] & 0xF3) | (up_ << 3) | (down_ << 2));
  }
  StatusOr<Ack> ack = Transact(bytes, n);
  if (!ack.ok()) return ack.status();
  if (!ack->acked) return false;  // resend the same bytes (same toggle bits)
  if (safelink) up_ ^= 1;
  HandleAckPayload(*ack);
  return true;
}

void RadioLink::HandleAckPayload(const Ack& ack) {
  if (ack.payload_size == 0) {
    ++empty_streak_;
    return;
  }
  if (safelink_.load()) {
    if ((ack.payload[0] & 0x04) != (down_ << 2)) {  // a resend of a packet we already have
      ++empty_streak_;
      return;
    }
    down_ ^= 1;
  }
  if (IsNullHeader(ack.payload[0])) {
    if (ack.payload_size >= 3 && ack.payload[1] == 0x01) {
      std::lock_guard<std::mutex> lock(stats_mutex_);
      stats_.rssi = ack.payload[2];
    }
    ++empty_streak_;  // the firmware fills idle ACKs with null packets: count them as empty
    return;
  }
  StatusOr<CrtpPacket> packet = PacketFromBytes(ack.payload, ack.payload_size);
  if (!packet.ok()) return;
  // The downlink header's link bits are the firmware's; clear them for the reader.
  packet->header = static_cast<uint8_t>(packet->header & 0xF3);
  rx_.push_back(*packet);
  empty_streak_ = 0;
}

Status RadioLink::Send(const CrtpPacket& packet) {
  for (int attempt = 0; attempt < config_.attempts_per_packet; ++attempt) {
    StatusOr<bool> acked = TransactPacket(packet);
    if (!acked.ok()) return acked.status();
    if (*acked) return Status::Ok();
    if (stats().consecutive_lost >= config_.lost_limit) {
      return Status::IoError("crazyradio: too many packets lost (" +
                             std::to_string(config_.lost_limit) + " in a row)");
    }
  }
  return Status::IoError("crazyradio: " + PacketToString(packet) + " not acknowledged after " +
                         std::to_string(config_.attempts_per_packet) + " attempts");
}

StatusOr<bool> RadioLink::Receive(int timeout_ms, CrtpPacket* out) {
  const double deadline_s = NowS() + timeout_ms / 1000.0;
  bool polled = false;
  while (true) {
    if (!rx_.empty()) {
      *out = rx_.front();
      rx_.pop_front();
      return true;
    }
    const double left_s = deadline_s - NowS();
    if (polled && left_s <= 0) return false;
    if (polled && empty_streak_ > config_.idle_streak) {
      // Idle: poll less often (cflib waits up to 10 ms for something to send).
      const double wait_s =
          left_s < config_.idle_backoff_ms / 1000.0 ? left_s : config_.idle_backoff_ms / 1000.0;
      std::this_thread::sleep_for(std::chrono::duration<double>(wait_s));
      if (NowS() >= deadline_s) return false;
    }
    StatusOr<bool> acked = TransactPacket(NullPacket());
    if (!acked.ok()) return acked.status();
    polled = true;
    if (!*acked && stats().consecutive_lost >= config_.lost_limit) {
      return Status::IoError("crazyradio: too many packets lost (" +
                             std::to_string(config_.lost_limit) + " in a row)");
    }
  }
}

void RadioLink::Close() { device_.reset(); }

RadioStats RadioLink::stats() const {
  std::lock_guard<std::mutex> lock(stats_mutex_);
  return stats_;
}

StatusOr<std::unique_ptr<Link>> OpenRadioLink(const std::string& uri,
                                              const RadioLinkConfig& config) {
  StatusOr<RadioUri> parsed = ParseRadioUri(uri);
  if (!parsed.ok()) return parsed.status();
  StatusOr<std::unique_ptr<UsbDevice>> device = OpenCrazyradio(parsed->dongle);
  if (!device.ok()) return device.status();
  StatusOr<std::unique_ptr<RadioLink>> link =
      RadioLink::Open(std::move(device).value(), *parsed, config);
  if (!link.ok()) return link.status();
  return std::unique_ptr<Link>(std::move(link).value());
}

}  // namespace hw
