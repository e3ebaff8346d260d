// Acceptance 2 of issue 3: the studio's 8 cameras served as GigE Vision devices on
// loopback; all 8 opened through Aravis, 100 software triggers each, 100 complete
// frames each, and every frame shows the scene instant of its trigger index —
// checked in the trigger record and in the pixels (the received bytes equal the
// renderer's own image of that frame, converted to the camera's pixel format).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>

#include "simulator/gv_server.h"
#include "simulator/studio.h"
#include "tests/integration/sim_gv/gv_test_client.h"

namespace hullcast::sim {
namespace {

using testing::GvClient;
using namespace std::chrono_literals;

constexpr int kCameras = 8;
constexpr int kTriggers = 100;
constexpr int kW = 320, kH = 240;

TEST(GvStudio, EightCamerasHundredTriggersSameSceneInstant) {
  std::vector<std::string> addresses;
  for (int i = 0; i < kCameras; ++i) addresses.push_back("127.0.0." + std::to_string(50 + i));
  const Status aliases = testing::EnsureLoopbackAliases(addresses);
  ASSERT_TRUE(aliases.ok()) << aliases.ToString();

  SimOptions sim;
  sim.num_cameras = kCameras;
  sim.width = kW;
  sim.height = kH;
  auto studio = Studio::Create(sim);
  ASSERT_TRUE(studio.ok()) << studio.status().ToString();
  StudioFrameSource source(**studio);

  ServeOptions options;
  options.first_address = addresses[0];
  // Three pixel formats across the room; content is compared byte for byte.
  const GvPixelFormat formats[3] = {GvPixelFormat::kRGB8, GvPixelFormat::kBayerRG8, GvPixelFormat::kMono8};
  for (int i = 0; i < kCameras; ++i) {
    char serial[16];
    std::snprintf(serial, sizeof(serial), "HC-SIM-%02d", i);
    options.cameras.push_back({source.camera_id(i), addresses[i], serial, formats[i % 3]});
  }
  auto server = GvServer::Start(source, options);
  ASSERT_TRUE(server.ok()) << server.status().ToString();

  std::vector<std::unique_ptr<GvClient>> clients;
  for (int i = 0; i < kCameras; ++i) {
    GvClient::Config cfg;
    cfg.pixel_format = GvPixelFormatName(formats[i % 3]);
    auto c = GvClient::Open(addresses[i], cfg);
    ASSERT_TRUE(c.ok()) << addresses[i] << ": " << c.status().ToString();
    EXPECT_EQ((*c)->Serial(), options.cameras[i].serial);
    clients.push_back(std::move(c).value());
  }

  int complete = 0, compared = 0;
  for (int k = 0; k < kTriggers; ++k) {
    for (auto& c : clients) ASSERT_TRUE(c->Trigger().ok()) << "trigger " << k;
    double instant = -1;
    for (int i = 0; i < kCameras; ++i) {
      auto r = clients[i]->Pop(10000);
      ASSERT_TRUE(r.ok()) << "camera " << i << " trigger " << k << ": " << r.status().ToString();
      ASSERT_EQ(r->status, ARV_BUFFER_STATUS_SUCCESS) << "camera " << i << " trigger " << k;
      ASSERT_EQ(r->width, kW);
      ASSERT_EQ(r->height, kH);
      auto e = (*server)->record().FindByFrameId(i, r->frame_id);
      ASSERT_TRUE(e.has_value()) << "camera " << i << ": frame id " << r->frame_id << " not recorded";
      EXPECT_EQ(e->trigger_index, k);
      EXPECT_EQ(e->scene_frame, k);
      EXPECT_TRUE(e->rendered);
      if (instant < 0) instant = e->scene_time_s;
      EXPECT_DOUBLE_EQ(e->scene_time_s, instant) << "camera " << i << " trigger " << k;
      ++complete;
      // Pixels: every 4th trigger on every camera (the reference render costs as
      // much as serving), and every trigger on camera k % 8.
      if (k % 4 == 0 || i == k % kCameras) {
        RenderedView ref;
        ASSERT_TRUE((*studio)->RenderView(k, i, &ref).ok());
        std::vector<uint8_t> expected(r->data.size());
        ASSERT_TRUE(ConvertRgbToGv(ref.rgb, formats[i % 3], 0, 0, kW, kH, expected.data(), expected.size()).ok());
        ASSERT_EQ(r->data.size(), static_cast<size_t>(kW) * kH * GvBytesPerPixel(formats[i % 3]));
        ASSERT_TRUE(std::equal(expected.begin(), expected.end(), r->data.begin()))
            << "camera " << i << " trigger " << k << ": pixels differ from the render of scene frame " << k;
        // A different instant must not match (the test can fail): frame k + 7 differs.
        if (k == 0) {
          RenderedView other;
          ASSERT_TRUE((*studio)->RenderView(k + 7, i, &other).ok());
          EXPECT_GT(cv::norm(other.rgb, ref.rgb, cv::NORM_L1), 0.0);
        }
        ++compared;
      }
    }
  }
  EXPECT_EQ(complete, kCameras * kTriggers);
  EXPECT_GT(compared, kCameras * kTriggers / 4);
  const ServeReport report = (*server)->Report();
  for (int i = 0; i < kCameras; ++i) {
    EXPECT_EQ(report.frames[i], static_cast<uint64_t>(kTriggers));
    EXPECT_EQ(report.render_failures[i], 0u);
  }
}

}  // namespace
}  // namespace hullcast::sim
