#include "hw/udp_link.h"

#include <cerrno>
#include <chrono>
#include <cstring>

#include <netdb.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

namespace hw {
namespace {

Status BadUri(const std::string& uri, const std::string& why) {
  return Status::InvalidArgument("uri", "'" + uri + "': " + why + " (expected udp://HOST:PORT)");
}

}  // namespace

StatusOr<UdpUri> ParseUdpUri(const std::string& uri) {
  const std::string scheme = "udp://";
  if (uri.compare(0, scheme.size(), scheme) != 0) return BadUri(uri, "not a udp:// URI");
  const std::string rest = uri.substr(scheme.size());
  const size_t colon = rest.rfind(':');
  if (colon == std::string::npos || colon == 0) return BadUri(uri, "missing host or port");
  UdpUri out;
  out.host = rest.substr(0, colon);
  if (out.host.size() >= 2 && out.host.front() == '[' && out.host.back() == ']') {
    out.host = out.host.substr(1, out.host.size() - 2);  // [::1]
  }
  const std::string port = rest.substr(colon + 1);
  if (port.empty() || port.size() > 5 ||
      port.find_first_not_of("0123456789") != std::string::npos) {
    return BadUri(uri, "port must be a number");
  }
  out.port = std::stoi(port);
  if (out.port < 1 || out.port > 65535) return BadUri(uri, "port must be in 1..65535");
  return out;
}

StatusOr<std::unique_ptr<UdpLink>> UdpLink::Open(const std::string& uri,
                                                 const UdpLinkConfig& config) {
  StatusOr<UdpUri> parsed = ParseUdpUri(uri);
  if (!parsed.ok()) return parsed.status();
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_DGRAM;
  addrinfo* found = nullptr;
  const std::string port = std::to_string(parsed->port);
  const int rc = getaddrinfo(parsed->host.c_str(), port.c_str(), &hints, &found);
  if (rc != 0) {
    return Status::IoError("udp: cannot resolve '" + parsed->host + "': " + gai_strerror(rc));
  }
  int fd = -1;
  std::string error;
  for (addrinfo* a = found; a != nullptr; a = a->ai_next) {
    fd = socket(a->ai_family, a->ai_socktype | SOCK_CLOEXEC, a->ai_protocol);
    if (fd < 0) {
      error = std::strerror(errno);
      continue;
    }
    if (connect(fd, a->ai_addr, a->ai_addrlen) == 0) break;
    error = std::strerror(errno);
    close(fd);
    fd = -1;
  }
  freeaddrinfo(found);
  if (fd < 0) return Status::IoError("udp: cannot open a socket to " + uri + ": " + error);
  std::unique_ptr<UdpLink> link(new UdpLink(uri, fd, config));
  if (config.send_hello) {
    const uint8_t hello = 0xF3;
    (void)send(fd, &hello, 1, MSG_NOSIGNAL);  // best effort: the peer may not be up yet
  }
  return link;
}

UdpLink::UdpLink(std::string uri, int fd, UdpLinkConfig config)
    : uri_(std::move(uri)), fd_(fd), config_(config) {}

UdpLink::~UdpLink() { UdpLink::Close(); }

Status UdpLink::Send(const CrtpPacket& packet) {
  const int fd = fd_.load();
  if (fd < 0) return Status::IoError("udp: link closed");
  uint8_t bytes[kCrtpMaxData + 1];
  const size_t n = PacketToBytes(packet, bytes);
  if (send(fd, bytes, n, MSG_NOSIGNAL) == static_cast<ssize_t>(n)) return Status::Ok();
  // A connected UDP socket reports an earlier ICMP "port unreachable" on the next call: the peer
  // is not listening (yet). That is silence, not a broken socket.
  if (errno == ECONNREFUSED) return Status::IoError("udp: " + uri_ + " refused (nobody listening)");
  return Status::IoError("udp: send to " + uri_ + " failed: " + std::strerror(errno));
}

StatusOr<bool> UdpLink::Receive(int timeout_ms, CrtpPacket* out) {
  const int fd = fd_.load();
  if (fd < 0) return Status::IoError("udp: link closed");
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  while (true) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
                          deadline - std::chrono::steady_clock::now())
                          .count();
    pollfd p{fd, POLLIN, 0};
    const int ready = poll(&p, 1, left > 0 ? static_cast<int>(left) : 0);
    if (ready < 0 && errno != EINTR) {
      return Status::IoError(std::string("udp: poll failed: ") + std::strerror(errno));
    }
    if (ready > 0) {
      uint8_t bytes[64];
      const ssize_t n = recv(fd, bytes, sizeof(bytes), MSG_DONTWAIT);
      if (n > 0 && n <= static_cast<ssize_t>(kCrtpMaxData + 1) && !IsNullHeader(bytes[0])) {
        StatusOr<CrtpPacket> packet = PacketFromBytes(bytes, static_cast<size_t>(n));
        if (packet.ok()) {
          *out = *packet;
          return true;
        }
      }
      if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != ECONNREFUSED &&
          errno != EINTR) {
        return Status::IoError(std::string("udp: receive failed: ") + std::strerror(errno));
      }
      // Null packets, empty or oversized datagrams and ICMP refusals are skipped.
    }
    if (std::chrono::steady_clock::now() >= deadline) return false;
  }
}

void UdpLink::Close() {
  const int fd = fd_.exchange(-1);
  if (fd < 0) return;
  if (config_.send_goodbye) {
    const uint8_t bye = 0xF4;
    (void)send(fd, &bye, 1, MSG_NOSIGNAL);
  }
  close(fd);
}

}  // namespace hw
