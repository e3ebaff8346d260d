#include "capture/usb_hotplug.h"

#include <libusb.h>

namespace hullcast::capture {

UsbHotplug::~UsbHotplug() { Stop(); }

int UsbHotplug::OnEvent(libusb_context*, void* device, int event, void* user) {
  auto* self = static_cast<UsbHotplug*>(user);
  auto* dev = static_cast<libusb_device*>(device);
  UsbEvent e;
  e.arrived = event == LIBUSB_HOTPLUG_EVENT_DEVICE_ARRIVED;
  libusb_device_descriptor d{};
  if (libusb_get_device_descriptor(dev, &d) == 0) {
    e.vendor_id = d.idVendor;
    e.product_id = d.idProduct;
  }
  e.bus = libusb_get_bus_number(dev);
  e.address = libusb_get_device_address(dev);
  self->events_.fetch_add(1);
  if (self->callback_) self->callback_(e);
  return 0;  // stay registered
}

Status UsbHotplug::Start(Callback callback) {
  Stop();
  callback_ = std::move(callback);
  if (libusb_init(&ctx_) != 0) {
    ctx_ = nullptr;
    error_ = "libusb_init failed (no USB here?): USB cameras are reopened by backoff only";
    return UnavailableError(error_);
  }
  if (!libusb_has_capability(LIBUSB_CAP_HAS_HOTPLUG)) {
    libusb_exit(ctx_);
    ctx_ = nullptr;
    error_ = "libusb has no hotplug support here: USB cameras are reopened by backoff only";
    return UnavailableError(error_);
  }
  const int r = libusb_hotplug_register_callback(
      ctx_, static_cast<libusb_hotplug_event>(LIBUSB_HOTPLUG_EVENT_DEVICE_ARRIVED | LIBUSB_HOTPLUG_EVENT_DEVICE_LEFT),
      LIBUSB_HOTPLUG_NO_FLAGS, LIBUSB_HOTPLUG_MATCH_ANY, LIBUSB_HOTPLUG_MATCH_ANY, LIBUSB_HOTPLUG_MATCH_ANY,
      [](libusb_context* c, libusb_device* d, libusb_hotplug_event ev, void* u) {
        return UsbHotplug::OnEvent(c, d, static_cast<int>(ev), u);
      },
      this, &handle_);
  if (r != LIBUSB_SUCCESS) {
    libusb_exit(ctx_);
    ctx_ = nullptr;
    error_ = std::string("libusb_hotplug_register_callback: ") + libusb_error_name(r);
    return UnavailableError(error_);
  }
  stop_ = false;
  running_ = true;
  thread_ = std::thread([this] {
    while (!stop_.load()) {
      timeval tv{0, 200000};  // wakes to see stop_
      libusb_handle_events_timeout_completed(ctx_, &tv, nullptr);
    }
  });
  return Status::Ok();
}

void UsbHotplug::Stop() {
  if (ctx_ == nullptr) return;
  stop_ = true;
  if (thread_.joinable()) thread_.join();
  if (running_) libusb_hotplug_deregister_callback(ctx_, handle_);
  running_ = false;
  libusb_exit(ctx_);
  ctx_ = nullptr;
}

}  // namespace hullcast::capture
