// libusb hotplug: starts where the platform supports it, and otherwise says why
// (health shows the reason); it must never take the daemon down.
#include <gtest/gtest.h>

#include "capture/usb_hotplug.h"

namespace hullcast::capture {
namespace {

TEST(UsbHotplug, StartsOrExplainsWhyNot) {
  UsbHotplug h;
  Status s = h.Start([](const UsbEvent&) {});
  if (s.ok()) {
    EXPECT_TRUE(h.available());
    EXPECT_TRUE(h.error().empty());
  } else {
    EXPECT_FALSE(h.available());
    EXPECT_NE(h.error().find("backoff"), std::string::npos) << h.error();
  }
  h.Stop();
  EXPECT_FALSE(h.available());
  h.Stop();  // idempotent
}

}  // namespace
}  // namespace hullcast::capture
