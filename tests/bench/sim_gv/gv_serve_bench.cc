// Room frames per second delivered through GigE Vision (8 cameras served by
// Aravis' fake camera on loopback, received by Aravis: software trigger on every
// camera, then one complete buffer from each) beside the baseline of the same
// 8 views rendered in process (one thread per camera, as the server renders).
// The ratio is the cost of the hardware-in-the-loop path.
// Usage: sim_gv_serve_bench [WIDTH HEIGHT [FRAMES]]   (default 640 480 40)
#include <cstdio>
#include <cstdlib>
#include <map>
#include <thread>

#include "core/clock.h"
#include "simulator/gv_server.h"
#include "simulator/studio.h"
#include "tests/integration/sim_gv/gv_test_client.h"

using namespace hullcast;
using namespace hullcast::sim;

int main(int argc, char** argv) {
  const int w = argc > 2 ? std::atoi(argv[1]) : 640, h = argc > 2 ? std::atoi(argv[2]) : 480;
  const int frames = argc > 3 ? std::atoi(argv[3]) : 40;
  constexpr int kCameras = 8;
  SimOptions so;
  so.num_cameras = kCameras;
  so.width = w;
  so.height = h;
  auto studio = Studio::Create(so);
  if (!studio.ok()) { std::fprintf(stderr, "%s\n", studio.status().ToString().c_str()); return 1; }

  // Baseline: render the room's views in process, one thread per camera.
  Stopwatch sw;
  for (int k = 0; k < frames; ++k) {
    std::vector<std::thread> threads;
    for (int c = 0; c < kCameras; ++c) {
      threads.emplace_back([&, c] {
        RenderedView v;
        (void)(*studio)->RenderView(1000 + k, c, &v);
      });
    }
    for (auto& t : threads) t.join();
  }
  const double render_fps = frames / (sw.ElapsedMs() * 1e-3);

  std::vector<std::string> addresses;
  for (int i = 0; i < kCameras; ++i) addresses.push_back("127.0.0." + std::to_string(50 + i));
  if (Status s = testing::EnsureLoopbackAliases(addresses); !s.ok()) { std::fprintf(stderr, "%s\n", s.ToString().c_str()); return 1; }
  StudioFrameSource source(**studio);
  ServeOptions options;
  options.first_address = addresses[0];
  if (const char* ps = std::getenv("GV_PACKET_SIZE")) options.packet_size = std::atoi(ps);
  auto server = GvServer::Start(source, options);
  if (!server.ok()) { std::fprintf(stderr, "%s\n", server.status().ToString().c_str()); return 1; }
  std::vector<std::unique_ptr<testing::GvClient>> clients;
  for (const auto& a : addresses) {
    auto c = testing::GvClient::Open(a, {});
    if (!c.ok()) { std::fprintf(stderr, "%s\n", c.status().ToString().c_str()); return 1; }
    clients.push_back(std::move(c).value());
  }
  // Warm-up round (first frames wait for the fake camera's idle poll).
  for (auto& c : clients) (void)c->TriggerAndPop(5000);
  sw.Reset();
  int complete = 0;
  std::map<int, int> statuses;
  for (int k = 0; k < frames; ++k) {
    for (auto& c : clients) (void)c->Trigger();
    for (auto& c : clients) {
      auto r = c->Pop(10000);
      complete += r.ok() && r->status == ARV_BUFFER_STATUS_SUCCESS;
      ++statuses[r.ok() ? static_cast<int>(r->status) : -100];
    }
  }
  const double served_fps = frames / (sw.ElapsedMs() * 1e-3);
  std::printf("sim_gv_serve_bench %dx%d, %d cameras, %d room frames (%d/%d buffers complete)\n", w, h, kCameras, frames,
              complete, frames * kCameras);
  for (const auto& [s, n] : statuses) std::printf("  buffer status %d: %d\n", s, n);
  std::printf("  served through GigE Vision: %.1f room frames/s\n", served_fps);
  std::printf("  baseline, in-process render: %.1f room frames/s\n", render_fps);
  std::printf("  ratio served/baseline: %.2f\n", served_fps / render_fps);
  return complete == frames * kCameras ? 0 : 1;
}
