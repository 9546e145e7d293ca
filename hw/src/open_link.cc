#include "hw/link.h"
#include "hw/radio_link.h"
#include "hw/udp_link.h"

namespace hw {

StatusOr<std::unique_ptr<Link>> OpenLink(const std::string& uri) {
  if (uri.rfind("udp://", 0) == 0) {
    StatusOr<std::unique_ptr<UdpLink>> link = UdpLink::Open(uri);
    if (!link.ok()) return link.status();
    return std::unique_ptr<Link>(std::move(link).value());
  }
  if (uri.rfind("radio://", 0) == 0) return OpenRadioLink(uri);
  return Status::InvalidArgument("uri", "'" + uri +
                                            "': unknown link (expected udp://HOST:PORT or "
                                            "radio://DONGLE/CHANNEL/RATE/ADDRESS)");
}

}  // namespace hw
