// UdpLink: CRTP over UDP as the software-in-the-loop simulators (CrazySim) and cflib's udp
// driver use it: one datagram = one CRTP packet [header][0..30 data], no framing, no handshake,
// no resends. Thread-safety: as Link.
#pragma once

#include <atomic>
#include <memory>
#include <string>

#include "hw/link.h"

namespace hw {

struct UdpUri {
  std::string host;  // name or address
  int port = 0;      // 1..65535
};
// "udp://HOST:PORT"; InvalidArgument (field "uri") otherwise.
StatusOr<UdpUri> ParseUdpUri(const std::string& uri);

struct UdpLinkConfig {
  // Send a 1-byte 0xF3 after opening: a valid null packet for new servers, and what the CrazySim
  // Gazebo plugin needs before it forwards anything.
  bool send_hello = true;
  // Send a 1-byte 0xF4 on close: only the Gazebo plugin wants it (elsewhere it arrives as an
  // empty echo request and comes back).
  bool send_goodbye = false;
};

class UdpLink : public Link {
 public:
  // Resolves the host and connects a UDP socket (no packet needs to come back for this to
  // succeed). InvalidArgument for a bad URI, IoError when the host does not resolve.
  static StatusOr<std::unique_ptr<UdpLink>> Open(const std::string& uri,
                                                 const UdpLinkConfig& config = {});
  ~UdpLink() override;
  UdpLink(const UdpLink&) = delete;
  UdpLink& operator=(const UdpLink&) = delete;

  std::string uri() const override { return uri_; }
  Status Send(const CrtpPacket& packet) override;
  StatusOr<bool> Receive(int timeout_ms, CrtpPacket* out) override;
  float quality() const override { return -1.0f; }
  bool lossy() const override { return false; }
  void Close() override;

 private:
  UdpLink(std::string uri, int fd, UdpLinkConfig config);
  std::string uri_;
  std::atomic<int> fd_;
  UdpLinkConfig config_;
};

}  // namespace hw
