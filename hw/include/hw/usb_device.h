// UsbDevice: the few USB calls the radio link needs (vendor control transfers, bulk transfers,
// the device's firmware version), so tests can replace the dongle with a fake that records them.
// OpenCrazyradio() is the real one, over libusb-1.0. Thread-safety: one thread at a time.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "engine/status.h"

namespace hw {

using engine::Status;
using engine::StatusOr;

inline constexpr uint16_t kCrazyradioVendorId = 0x1915;
inline constexpr uint16_t kCrazyradioProductId = 0x7777;
inline constexpr uint8_t kUsbVendorOut = 0x40;  // bmRequestType: vendor, host->device, device
inline constexpr uint8_t kUsbVendorIn = 0xC0;
inline constexpr uint8_t kRadioEndpointOut = 0x01;
inline constexpr uint8_t kRadioEndpointIn = 0x81;

class UsbDevice {
 public:
  virtual ~UsbDevice() = default;
  // A control transfer of `length` bytes at `data` (read for IN request types). Returns the
  // bytes transferred; IoError when the device refuses or is gone.
  virtual StatusOr<int> ControlTransfer(uint8_t request_type, uint8_t request, uint16_t value,
                                        uint16_t index, uint8_t* data, uint16_t length,
                                        int timeout_ms) = 0;
  // A bulk transfer on `endpoint` (bit 7 set = IN). Returns the bytes transferred (0 on an IN
  // timeout); IoError when the device refuses or is gone.
  virtual StatusOr<int> BulkTransfer(uint8_t endpoint, uint8_t* data, int length,
                                     int timeout_ms) = 0;
  virtual uint16_t bcd_device() const = 0;  // firmware version, hex "major.minor" (0x0055: 0.55)
  virtual std::string serial() const = 0;
};

// Opens a Crazyradio (USB 1915:7777): `dongle` is an index in enumeration order ("0") or a serial
// number. Selects configuration 1 and claims interface 0. NotFound when no such dongle is
// plugged in; IoError when libusb or the OS refuses (permissions: see the udev rule in the
// brief).
StatusOr<std::unique_ptr<UsbDevice>> OpenCrazyradio(const std::string& dongle);

}  // namespace hw
