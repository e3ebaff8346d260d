// USB hotplug notifications (libusb 1.0, libusb_hotplug_register_callback) so the
// daemon reopens a UVC / USB3 Vision camera as soon as it is plugged back in,
// instead of waiting out its reopen backoff. Where the platform's libusb has no
// hotplug support (LIBUSB_CAP_HAS_HOTPLUG false, or no USB at all in a
// container), available() is false with the reason in error(); the daemon then
// relies on its reopen backoff alone and says so in health.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <thread>

#include "core/status.h"

struct libusb_context;

namespace hullcast::capture {

struct UsbEvent {
  bool arrived = false;  // false: left
  uint16_t vendor_id = 0, product_id = 0;
  uint8_t bus = 0, address = 0;
};

class UsbHotplug {
 public:
  using Callback = std::function<void(const UsbEvent&)>;
  UsbHotplug() = default;
  ~UsbHotplug();

  // Starts the event thread; the callback runs on it. Unavailable when hotplug
  // is not supported here (the object stays usable: available() is false).
  Status Start(Callback callback);
  void Stop();
  bool available() const { return running_; }
  const std::string& error() const { return error_; }
  uint64_t events() const { return events_.load(); }

  // libusb's C callback.
  static int OnEvent(libusb_context* ctx, void* device, int event, void* user);

 private:
  libusb_context* ctx_ = nullptr;
  int handle_ = 0;
  Callback callback_;
  std::atomic<bool> stop_{false};
  bool running_ = false;
  std::string error_;
  std::thread thread_;
  std::atomic<uint64_t> events_{0};
};

}  // namespace hullcast::capture
