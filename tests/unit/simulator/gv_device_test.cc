// The event-driven GigE Vision device (simulator/gv_device.h) through Aravis'
// own receiver (ArvCamera/ArvGvStream) on a loopback address: GVCP control,
// GenICam features, software triggers answered one frame each with the filled
// pixels, whole-frame drops, and a second controller locked out. Binds
// 127.0.0.59:3956 (no other test uses that address); skips when the alias is
// missing (deploy/loopback-aliases).
#include "simulator/gv_device.h"

#include <arv.h>

#include <atomic>
#include <cstring>
#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/clock.h"
#include "simulator/gv_server.h"

namespace hullcast::sim {
namespace {

constexpr const char* kAddress = "127.0.0.59";

struct FillState {
  std::atomic<int> calls{0};
  std::atomic<int> drop_call{-1};  // the call whose frame is dropped
  GvDevice* device = nullptr;
};

// Every pixel = the number of the fill (mod 256), so a frame shows which fill it came from.
void Fill(ArvBuffer* buffer, void* data, guint32, guint32, ArvPixelFormat) {
  auto* s = static_cast<FillState*>(data);
  const int n = s->calls.fetch_add(1);
  s->device->SetDropping(n == s->drop_call.load());
  size_t ignored = 0;
  auto* p = static_cast<uint8_t*>(const_cast<void*>(arv_buffer_get_data(buffer, &ignored)));
  const size_t size = static_cast<size_t>(arv_buffer_get_image_width(buffer)) * arv_buffer_get_image_height(buffer);
  if (p != nullptr) std::memset(p, n & 0xff, size);
}

class GvDeviceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    // The device binds a loopback alias that deploy/loopback-aliases adds (the
    // README's test command runs it); without it there is nothing to test.
    if (!CheckInterfaceAddresses({kAddress}).ok()) GTEST_SKIP() << kAddress << " is not on an interface (deploy/loopback-aliases)";
    auto d = GvDevice::Start(kAddress, "HC-DEV-00");
    ASSERT_TRUE(d.ok()) << d.status().ToString();
    device_ = std::move(d).value();
    fill_.device = device_.get();
    arv_fake_camera_set_fill_pattern(device_->fake(), &Fill, &fill_);
    arv_fake_camera_write_register(device_->fake(), ARV_FAKE_CAMERA_REGISTER_WIDTH, 64);
    arv_fake_camera_write_register(device_->fake(), ARV_FAKE_CAMERA_REGISTER_HEIGHT, 48);
    arv_fake_camera_write_register(device_->fake(), 0x0d04, 1500);  // GevSCPSPacketSize: several packets per frame
  }
  void TearDown() override {
    if (stream_ != nullptr) g_object_unref(stream_);
    if (camera_ != nullptr) {
      arv_camera_stop_acquisition(camera_, nullptr);
      g_object_unref(camera_);
    }
    device_.reset();
  }

  void OpenSoftwareTrigger() {
    GError* err = nullptr;
    camera_ = arv_camera_new(kAddress, &err);
    ASSERT_NE(camera_, nullptr) << (err ? err->message : "?");
    EXPECT_STREQ(arv_camera_get_device_serial_number(camera_, nullptr), "HC-DEV-00");
    arv_camera_set_pixel_format(camera_, ARV_PIXEL_FORMAT_MONO_8, &err);
    arv_camera_set_acquisition_mode(camera_, ARV_ACQUISITION_MODE_CONTINUOUS, &err);
    arv_camera_set_string(camera_, "TriggerSelector", "FrameStart", &err);
    arv_camera_set_string(camera_, "TriggerMode", "On", &err);
    arv_camera_set_string(camera_, "TriggerSource", "Software", &err);
    ASSERT_EQ(err, nullptr) << err->message;
    stream_ = arv_camera_create_stream(camera_, nullptr, nullptr, &err);
    ASSERT_NE(stream_, nullptr) << (err ? err->message : "?");
    const guint payload = arv_camera_get_payload(camera_, nullptr);
    ASSERT_EQ(payload, 64u * 48u);
    for (int i = 0; i < 8; ++i) arv_stream_push_buffer(stream_, arv_buffer_new(payload, nullptr));
    arv_camera_start_acquisition(camera_, &err);
    ASSERT_EQ(err, nullptr) << err->message;
  }

  std::unique_ptr<GvDevice> device_;
  FillState fill_;
  ArvCamera* camera_ = nullptr;
  ArvStream* stream_ = nullptr;
};

TEST_F(GvDeviceTest, EverySoftwareTriggerIsAnsweredWithOneFrame) {
  OpenSoftwareTrigger();
  if (HasFatalFailure()) return;
  uint64_t last_id = 0;
  for (int i = 0; i < 10; ++i) {
    GError* err = nullptr;
    arv_camera_software_trigger(camera_, &err);
    ASSERT_EQ(err, nullptr) << err->message;
    ArvBuffer* b = arv_stream_timeout_pop_buffer(stream_, 5'000'000);
    ASSERT_NE(b, nullptr) << "trigger " << i << " was not answered";
    EXPECT_EQ(arv_buffer_get_status(b), ARV_BUFFER_STATUS_SUCCESS);
    EXPECT_EQ(arv_buffer_get_image_width(b), 64);
    EXPECT_EQ(arv_buffer_get_image_height(b), 48);
    size_t size = 0;
    const auto* p = static_cast<const uint8_t*>(arv_buffer_get_data(b, &size));
    ASSERT_EQ(size, 64u * 48u);
    // The fill of this trigger, whole (the last packet too).
    EXPECT_EQ(p[0], static_cast<uint8_t>(fill_.calls.load() - 1));
    EXPECT_EQ(p[size - 1], p[0]);
    const uint64_t id = arv_buffer_get_frame_id(b);
    if (i > 0) {
      EXPECT_EQ(id, last_id == 65535 ? 1u : last_id + 1);
    }
    last_id = id;
    arv_stream_push_buffer(stream_, b);
  }
  EXPECT_EQ(fill_.calls.load(), 10);
  EXPECT_EQ(device_->counters().frames_sent, 10u);
  EXPECT_GT(device_->counters().gvcp_packets, 10u);
}

TEST_F(GvDeviceTest, ADroppedFrameNeverArrivesAndTheNextOneDoes) {
  OpenSoftwareTrigger();
  if (HasFatalFailure()) return;
  fill_.drop_call = 1;
  std::vector<int> values;
  for (int i = 0; i < 3; ++i) {
    arv_camera_software_trigger(camera_, nullptr);
    // Wait for the fill, not for a frame: the dropped one never comes.
    Deadline filled(std::chrono::seconds(5));
    while (fill_.calls.load() <= i && !filled.Expired()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));  // polling interval inside the deadline
    }
    ASSERT_GT(fill_.calls.load(), i);
  }
  for (;;) {
    ArvBuffer* b = arv_stream_timeout_pop_buffer(stream_, 1'000'000);
    if (b == nullptr) break;
    size_t size = 0;
    if (arv_buffer_get_status(b) == ARV_BUFFER_STATUS_SUCCESS) {
      values.push_back(static_cast<const uint8_t*>(arv_buffer_get_data(b, &size))[0]);
    }
    arv_stream_push_buffer(stream_, b);
  }
  EXPECT_THAT(values, ::testing::ElementsAre(0, 2));
  EXPECT_EQ(device_->counters().frames_dropped, 1u);
}

TEST_F(GvDeviceTest, OnlyTheControllerMayWrite) {
  OpenSoftwareTrigger();
  if (HasFatalFailure()) return;
  GError* err = nullptr;
  ArvCamera* second = arv_camera_new(kAddress, &err);
  if (second == nullptr) {
    // Aravis may refuse to open a device another controller holds: also a lock-out.
    g_clear_error(&err);
    return;
  }
  arv_camera_set_integer(second, "Width", 32, &err);
  EXPECT_NE(err, nullptr) << "a second controller changed Width";
  g_clear_error(&err);
  g_object_unref(second);
  guint32 width = 0;
  arv_fake_camera_read_register(device_->fake(), ARV_FAKE_CAMERA_REGISTER_WIDTH, &width);
  EXPECT_EQ(width, 64u);
}

}  // namespace
}  // namespace hullcast::sim
