// Link: one transport for CRTP packets between this computer and one Crazyflie. Two exist:
// udp:// (software-in-the-loop and the emulator, one datagram per packet) and radio:// (a
// Crazyradio PA over USB, where downlink packets ride in the ACKs of uplink ones).
// Thread-safety: Send/Receive/Close are called by one thread at a time (the Connection's I/O
// thread); uri() and quality() may be read from any thread.
#pragma once

#include <memory>
#include <string>

#include "hw/crtp.h"

namespace hw {

class Link {
 public:
  virtual ~Link() = default;
  virtual std::string uri() const = 0;

  // Sends one packet. Ok when it left (UDP) or was acknowledged (radio, after the configured
  // attempts). IoError when it could not be delivered or the link is broken; the caller decides
  // from silence whether the peer is gone, not from one failed send.
  virtual Status Send(const CrtpPacket& packet) = 0;
  // Waits up to timeout_ms for one downlink packet (null packets are dropped). true and *out
  // set when one arrived, false on timeout, IoError when the transport failed. The radio polls
  // with null packets while waiting, since the Crazyflie can only answer in an ACK.
  virtual StatusOr<bool> Receive(int timeout_ms, CrtpPacket* out) = 0;
  // 0..1: share of recent uplink packets acknowledged (radio); < 0 when the transport has no
  // acknowledgements (UDP) and the caller must measure quality itself.
  virtual float quality() const = 0;
  // True when packets can be lost without the transport noticing (radio without safelink), so
  // requests must be resent when no reply comes.
  virtual bool lossy() const = 0;
  virtual void Close() = 0;
};

// Opens "udp://HOST:PORT" or "radio://N/CH/RATE/ADDR" with default settings. InvalidArgument
// (field "uri") for a malformed or unknown URI; NotFound when no Crazyradio is plugged in; IoError
// when the socket or USB device cannot be opened.
StatusOr<std::unique_ptr<Link>> OpenLink(const std::string& uri);

}  // namespace hw
