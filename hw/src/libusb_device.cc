// The only file that includes libusb.h.
#include <string>
#include <vector>

#include <libusb.h>

#include "hw/usb_device.h"

namespace hw {
namespace {

std::string UsbError(int rc) { return std::string(libusb_error_name(rc)); }

class LibusbDevice : public UsbDevice {
 public:
  LibusbDevice(libusb_context* context, libusb_device_handle* handle, uint16_t bcd,
               std::string serial)
      : context_(context), handle_(handle), bcd_(bcd), serial_(std::move(serial)) {}
  ~LibusbDevice() override {
    libusb_release_interface(handle_, 0);
    libusb_close(handle_);
    libusb_exit(context_);
  }
  LibusbDevice(const LibusbDevice&) = delete;
  LibusbDevice& operator=(const LibusbDevice&) = delete;

  StatusOr<int> ControlTransfer(uint8_t request_type, uint8_t request, uint16_t value,
                                uint16_t index, uint8_t* data, uint16_t length,
                                int timeout_ms) override {
    const int rc = libusb_control_transfer(handle_, request_type, request, value, index, data,
                                           length, static_cast<unsigned>(timeout_ms));
    if (rc < 0) {
      return Status::IoError("crazyradio: control request " + std::to_string(request) +
                             " failed: " + UsbError(rc));
    }
    return rc;
  }

  StatusOr<int> BulkTransfer(uint8_t endpoint, uint8_t* data, int length, int timeout_ms) override {
    int transferred = 0;
    const int rc = libusb_bulk_transfer(handle_, endpoint, data, length, &transferred,
                                        static_cast<unsigned>(timeout_ms));
    if (rc == LIBUSB_ERROR_TIMEOUT) return transferred;
    if (rc < 0) {
      return Status::IoError("crazyradio: bulk transfer on endpoint " + std::to_string(endpoint) +
                             " failed: " + UsbError(rc));
    }
    return transferred;
  }

  uint16_t bcd_device() const override { return bcd_; }
  std::string serial() const override { return serial_; }

 private:
  libusb_context* context_;
  libusb_device_handle* handle_;
  uint16_t bcd_;
  std::string serial_;
};

bool IsIndex(const std::string& dongle) {
  return !dongle.empty() && dongle.size() < 10 &&
         dongle.find_first_not_of("0123456789") == std::string::npos;
}

std::string ReadSerial(libusb_device_handle* handle, const libusb_device_descriptor& desc) {
  if (desc.iSerialNumber == 0) return "";
  unsigned char buf[128];
  const int n = libusb_get_string_descriptor_ascii(handle, desc.iSerialNumber, buf, sizeof(buf));
  return n > 0 ? std::string(reinterpret_cast<char*>(buf), static_cast<size_t>(n)) : "";
}

}  // namespace

StatusOr<std::unique_ptr<UsbDevice>> OpenCrazyradio(const std::string& dongle) {
  libusb_context* context = nullptr;
  int rc = libusb_init(&context);
  if (rc < 0) return Status::IoError("crazyradio: libusb cannot start: " + UsbError(rc));
  libusb_device** list = nullptr;
  const ssize_t n = libusb_get_device_list(context, &list);
  if (n < 0) {
    libusb_exit(context);
    return Status::IoError("crazyradio: cannot list USB devices: " + UsbError(static_cast<int>(n)));
  }
  const bool by_index = IsIndex(dongle);
  const int wanted_index = by_index ? std::stoi(dongle) : -1;
  int seen = 0;
  libusb_device_handle* handle = nullptr;
  libusb_device_descriptor chosen{};
  std::string serial;
  std::string open_error;
  for (ssize_t i = 0; i < n && handle == nullptr; ++i) {
    libusb_device_descriptor desc{};
    if (libusb_get_device_descriptor(list[i], &desc) != 0) continue;
    if (desc.idVendor != kCrazyradioVendorId || desc.idProduct != kCrazyradioProductId) continue;
    const int this_index = seen++;
    if (by_index && this_index != wanted_index) continue;
    libusb_device_handle* h = nullptr;
    rc = libusb_open(list[i], &h);
    if (rc < 0) {
      open_error = UsbError(rc);
      if (by_index) break;
      continue;
    }
    const std::string s = ReadSerial(h, desc);
    if (!by_index && s != dongle) {
      libusb_close(h);
      continue;
    }
    handle = h;
    chosen = desc;
    serial = s;
  }
  libusb_free_device_list(list, 1);
  if (handle == nullptr) {
    libusb_exit(context);
    if (!open_error.empty()) {
      return Status::IoError("crazyradio: found a dongle but cannot open it (" + open_error +
                             "); check the udev rule for 1915:7777 and the plugdev group");
    }
    return Status::NotFound("crazyradio: no Crazyradio (USB 1915:7777) " +
                            (by_index ? "with index " + dongle : "with serial " + dongle) +
                            " is plugged in (" + std::to_string(seen) + " found)");
  }
  // The order cflib uses on Linux: reset after opening, then configuration 1. A reset that makes
  // the device re-enumerate leaves the handle unusable; report that instead of carrying on.
  rc = libusb_reset_device(handle);
  if (rc == 0) rc = libusb_set_configuration(handle, 1);
  if (rc == 0) rc = libusb_claim_interface(handle, 0);
  if (rc < 0) {
    libusb_close(handle);
    libusb_exit(context);
    return Status::IoError("crazyradio: cannot configure the dongle: " + UsbError(rc));
  }
  return std::unique_ptr<UsbDevice>(
      new LibusbDevice(context, handle, chosen.bcdDevice, std::move(serial)));
}

}  // namespace hw
