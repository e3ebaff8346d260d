// Acceptance 3 of issue 6: the viewer page loads in headless chromium,
// receives frames over WebSocket (#frame-counter advances) and a screenshot
// of its canvas shows the mesh (coloured pixels, not background or grid).
// The screenshot is kept: <build>/artifacts/viewer.png.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include <array>
#include <cstdio>
#include <filesystem>
#include <thread>

#include "core/transport.h"
#include "server/gateway.h"
#include "tests/unit/server/synthetic_mesh.h"

namespace hullcast::server {
namespace {

namespace fs = std::filesystem;

std::string RunCapture(const std::string& command, int* exit_code) {
  std::string out;
  FILE* p = popen(command.c_str(), "r");
  if (!p) return out;
  std::array<char, 4096> buf;
  while (size_t n = fread(buf.data(), 1, buf.size(), p)) out.append(buf.data(), n);
  *exit_code = pclose(p);
  return out;
}

TEST(ViewerInChromium, LoadsReceivesFramesAndDrawsTheMesh) {
  const fs::path web = DefaultWebRoot();
  ASSERT_TRUE(fs::exists(web / "node_modules/playwright-core/package.json"))
      << "playwright-core missing: run deploy/bootstrap (npm install in server/web)";
  ASSERT_TRUE(fs::exists(web / "node_modules/three/build/three.module.js")) << "three missing: npm install in server/web";
  const char* chromium = std::getenv("HULLCAST_CHROMIUM");
  ASSERT_TRUE(fs::exists(chromium ? chromium : "/usr/bin/chromium")) << "Debian chromium is not installed";

  auto upstream = transport::Bind(zmq::socket_type::pub, "tcp://127.0.0.1:*");
  ASSERT_TRUE(upstream.ok());
  GatewayOptions o;
  o.mesh_endpoint = transport::LastEndpoint(upstream.value());
  o.track_endpoint.clear();
  o.health_endpoint.clear();
  o.client_pub.clear();
  o.http_port = 0;
  auto gw = Gateway::Start(o);
  ASSERT_TRUE(gw.ok()) << gw.status().ToString();

  // 25 fps publisher for the whole test.
  std::atomic<bool> stop{false};
  std::thread publisher([&] {
    std::vector<TriangleMesh> meshes;
    for (int i = 0; i < 8; ++i) meshes.push_back(testing::SyntheticBody(i));
    auto next = std::chrono::steady_clock::now();
    for (uint64_t id = 1; !stop; ++id) {
      (void)transport::Send(upstream.value(), "mesh", testing::SyntheticMeshFrame(id, WallNanos(), meshes[id % 8]));
      next += std::chrono::milliseconds(40);
      std::this_thread::sleep_until(next);
    }
  });

  const fs::path artifacts = fs::path(HULLCAST_BINARY_DIR) / "artifacts";
  fs::create_directories(artifacts);
  const fs::path page_png = artifacts / "viewer.png";
  const fs::path png = artifacts / "viewer_canvas.png";
  fs::remove(png);
  fs::remove(page_png);
  const std::string script = std::string(HULLCAST_SOURCE_DIR) + "/tests/integration/server_browser/viewer_check.mjs";
  const std::string command = "timeout 150 node '" + script + "' '" + gw.value()->url() + "' '" + page_png.string() +
                              "' '" + png.string() + "' '" + web.string() + "' 2>&1";
  int exit_code = -1;
  const std::string output = RunCapture(command, &exit_code);
  stop = true;
  publisher.join();
  std::printf("%s", output.c_str());
  ASSERT_EQ(exit_code, 0) << output;

  const size_t at = output.find("RESULT ");
  ASSERT_NE(at, std::string::npos) << output;
  const std::string result = output.substr(at);
  // The counter advanced by at least 10 frames while we watched.
  int first = -1, second = -1;
  ASSERT_EQ(std::sscanf(result.c_str(), "RESULT {\"first\":%d,\"second\":%d", &first, &second), 2) << result;
  EXPECT_GE(first, 1);
  EXPECT_GE(second, first + 10);
  EXPECT_THAT(result, ::testing::HasSubstr("\"vertexCount\":" + std::to_string(testing::SyntheticBody(0).num_vertices())));
  // The record button's endpoint answers the documented "not available" error.
  EXPECT_THAT(result, ::testing::HasSubstr("\"record\":{\"status\":503"));

  // Foreground = coloured pixels: the background (#15171c) and the grid are
  // grey (max - min channel < 20); the body's vertex colours are saturated.
  cv::Mat image = cv::imread(png.string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(image.empty()) << png;
  size_t coloured = 0;
  for (int y = 0; y < image.rows; ++y)
    for (int x = 0; x < image.cols; ++x) {
      const cv::Vec3b p = image.at<cv::Vec3b>(y, x);
      const int mx = std::max({p[0], p[1], p[2]}), mn = std::min({p[0], p[1], p[2]});
      if (mx - mn > 30) ++coloured;
    }
  const double fraction = double(coloured) / double(image.total());
  std::printf("viewer screenshot: %s; canvas %s (%dx%d): mesh pixels %zu (%.1f %% of the canvas)\n",
              page_png.c_str(), png.c_str(), image.cols, image.rows, coloured, 100 * fraction);
  EXPECT_TRUE(fs::exists(page_png));
  EXPECT_GT(fraction, 0.01);
}

}  // namespace
}  // namespace hullcast::server
