#include "hw/fake_crazyflie.h"

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <vector>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include "fake_firmware.h"

namespace hw {
namespace {

double NowS() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace

const char* FakeFlightModeName(FakeFlightMode mode) {
  switch (mode) {
    case FakeFlightMode::kIdle:
      return "idle";
    case FakeFlightMode::kHighLevel:
      return "high_level";
    case FakeFlightMode::kLowLevel:
      return "low_level";
    case FakeFlightMode::kLevelOut:
      return "level_out";
    case FakeFlightMode::kLocked:
      return "locked";
    case FakeFlightMode::kCrashed:
      return "crashed";
  }
  return "unknown";
}

Status FakeCrazyflieConfig::Validate() const {
  if (udp_port < 0 || udp_port > 65535) {
    return Status::InvalidArgument("udp_port", "must be in 0..65535");
  }
  if (protocol_version < 4 || protocol_version > 255) {
    return Status::InvalidArgument("protocol_version", "must be in 4..255 (TOC V2)");
  }
  auto in = [](float v, float lo, float hi) { return std::isfinite(v) && v >= lo && v <= hi; };
  if (!in(laser_range_m, 0.1f, 10.0f)) {
    return Status::InvalidArgument("laser_range_m", "must be in [0.1, 10]");
  }
  if (!in(velocity_tau_s, 0.0f, 2.0f)) {
    return Status::InvalidArgument("velocity_tau_s", "must be in [0, 2]");
  }
  if (!in(drone_radius_m, 0.0f, 0.5f)) {
    return Status::InvalidArgument("drone_radius_m", "must be in [0, 0.5]");
  }
  if (!in(battery_v, 0.0f, 5.0f)) return Status::InvalidArgument("battery_v", "must be in [0, 5]");
  if (tick_ms < 1 || tick_ms > 50) return Status::InvalidArgument("tick_ms", "must be in 1..50");
  if (!in(watchdog_level_out_s, 0.05f, 10.0f) || !in(watchdog_off_s, watchdog_level_out_s, 30.0f)) {
    return Status::InvalidArgument("watchdog_off_s",
                                   "need 0.05 <= watchdog_level_out_s <= watchdog_off_s <= 30");
  }
  return Status::Ok();
}

FakeCrazyflie::FakeCrazyflie(const engine::World& world, const FakeCrazyflieConfig& config)
    : firmware_(new FakeFirmware(world, config, NowS())), config_(config) {}

FakeCrazyflie::~FakeCrazyflie() { Stop(); }

Status FakeCrazyflie::Start() {
  if (running_.load()) return Status::FailedPrecondition("the emulator is already running");
  ENGINE_RETURN_IF_ERROR(config_.Validate());
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<uint16_t>(config_.udp_port));
  if (inet_pton(AF_INET, config_.host.c_str(), &addr.sin_addr) != 1) {
    return Status::InvalidArgument("host", "'" + config_.host + "' is not an IPv4 address");
  }
  const int fd = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return Status::IoError(std::string("emulator: socket: ") + std::strerror(errno));
  if (bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0) {
    const std::string why = std::strerror(errno);
    close(fd);
    return Status::IoError("emulator: cannot bind udp " + config_.host + ":" +
                           std::to_string(config_.udp_port) + ": " + why);
  }
  socklen_t len = sizeof(addr);
  getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len);
  fd_ = fd;
  port_ = ntohs(addr.sin_port);
  running_ = true;
  thread_ = std::thread([this] { Loop(); });
  return Status::Ok();
}

void FakeCrazyflie::Stop() {
  running_ = false;
  if (thread_.joinable()) thread_.join();
  if (fd_ >= 0) {
    close(fd_);
    fd_ = -1;
  }
}

std::string FakeCrazyflie::uri() const {
  return "udp://" + config_.host + ":" + std::to_string(port_);
}

void FakeCrazyflie::set_drop_all(bool drop) { drop_all_ = drop; }

void FakeCrazyflie::set_stream_ranges(bool stream) {
  std::lock_guard<std::mutex> lock(mutex_);
  firmware_->set_stream_ranges(stream);
}

void FakeCrazyflie::set_battery_v(float volts) {
  std::lock_guard<std::mutex> lock(mutex_);
  firmware_->set_battery_v(volts);
}

void FakeCrazyflie::set_decks(bool multiranger, bool flow) {
  std::lock_guard<std::mutex> lock(mutex_);
  firmware_->set_decks(multiranger, flow);
}

FakeCrazyflieState FakeCrazyflie::state() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return firmware_->state(NowS());
}

void FakeCrazyflie::Loop() {
  sockaddr_storage client{};
  socklen_t client_len = 0;  // 0 until the first datagram names the client
  std::vector<CrtpPacket> out;
  const double tick_s = config_.tick_ms / 1000.0;
  double next_tick_s = NowS();
  while (running_.load()) {
    out.clear();
    const double wait_s = next_tick_s - NowS();
    pollfd p{fd_, POLLIN, 0};
    const int ready = poll(&p, 1, wait_s > 0 ? static_cast<int>(std::ceil(wait_s * 1000.0)) : 0);
    if (ready > 0) {
      uint8_t bytes[64];
      sockaddr_storage from{};
      socklen_t from_len = sizeof(from);
      const ssize_t n = recvfrom(fd_, bytes, sizeof(bytes), MSG_DONTWAIT,
                                 reinterpret_cast<sockaddr*>(&from), &from_len);
      if (n > 0 && !drop_all_.load()) {
        client = from;  // the client is whoever spoke last (CrazySim's MuJoCo backend rule)
        client_len = from_len;
        if (n == 1 && bytes[0] == 0xFF) {
          out.push_back(NullPacket());  // scan probe: any answer means "present"
        } else if (!IsNullHeader(bytes[0])) {
          StatusOr<CrtpPacket> packet = PacketFromBytes(bytes, static_cast<size_t>(n));
          if (packet.ok()) {
            std::lock_guard<std::mutex> lock(mutex_);
            firmware_->Handle(*packet, NowS(), &out);
          }
        }
      }
    }
    const double now_s = NowS();
    if (now_s >= next_tick_s) {
      std::lock_guard<std::mutex> lock(mutex_);
      firmware_->Step(now_s, &out);
      next_tick_s += tick_s;
      if (next_tick_s < now_s) next_tick_s = now_s + tick_s;  // fell behind: do not burst
    }
    if (drop_all_.load() || client_len == 0) continue;
    for (const CrtpPacket& packet : out) {
      uint8_t bytes[kCrtpMaxData + 1];
      const size_t n = PacketToBytes(packet, bytes);
      (void)sendto(fd_, bytes, n, MSG_DONTWAIT, reinterpret_cast<sockaddr*>(&client), client_len);
    }
  }
}

}  // namespace hw
