// The simulated room's cameras alone, as the capture daemon drives them (issue
// 6, acceptance 7: the camera half of trigger → browser): 8 cameras served on
// loopback (GvServer + the studio renderer, software trigger on the room clock
// `trigger_clock_hz`), each triggered at wall time n × 40 ms by its own thread
// and received through Aravis (ArvGvStream) like capture/aravis_camera.cc.
// Prints, over the measured window:
//  - trigger → frame received (the buffer popped from the Aravis stream), per
//    view, p50 / p99 / max, and how many of the triggered views came back;
//  - CPU of every thread of the process by name (% of one core): the sim's
//    render threads (sim-prefetch), device threads (gv-stream, gv-gvcp or
//    Aravis' fake camera), Aravis' receive threads (arv_gv_stream), the
//    trigger and receive loops of this bench;
//  - the load average, since wall latency on a shared 2-core host depends on it.
// Baseline in the same process: the same views rendered by one thread (the
// renderer alone, CPU % of one core at 25 fps), so the serving overhead shows.
//
// Usage: sim_gv_paced_bench [--device hullcast|aravis] [--seconds S]
//                           [--width W --height H] [--pixel-format F]
//                           [--prefetch-threads N] [--prefetch-ahead N]
// Loopback addresses 127.0.0.58-65 (the other benches: 40-47 latency, 50-57 serve).
#include <pthread.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstring>
#include <dirent.h>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "core/clock.h"
#include "core/log.h"
#include "simulator/gv_server.h"
#include "simulator/studio.h"
#include "tests/integration/sim_gv/gv_test_client.h"

using namespace hullcast;
using namespace hullcast::sim;

namespace {

constexpr int64_t kPeriodNs = 40'000'000;

// CPU seconds per thread name of this process.
std::map<std::string, std::pair<int, double>> ThreadCpu() {
  std::map<std::string, std::pair<int, double>> out;
  static const double tick = static_cast<double>(sysconf(_SC_CLK_TCK));
  DIR* d = opendir("/proc/self/task");
  if (d == nullptr) return out;
  while (dirent* e = readdir(d)) {
    if (e->d_name[0] == '.') continue;
    std::ifstream in(std::string("/proc/self/task/") + e->d_name + "/stat");
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const size_t open = text.find('('), close = text.rfind(')');
    if (open == std::string::npos || close == std::string::npos) continue;
    const std::string name = text.substr(open + 1, close - open - 1);
    std::istringstream rest(text.substr(close + 2));
    std::vector<std::string> f;
    for (std::string t; rest >> t;) f.push_back(t);
    if (f.size() < 13) continue;
    auto& slot = out[name];
    slot.first += 1;
    slot.second += (std::stod(f[11]) + std::stod(f[12])) / tick;
  }
  closedir(d);
  return out;
}

std::string LoadAverage() {
  std::ifstream in("/proc/loadavg");
  double a = 0, b = 0, c = 0;
  in >> a >> b >> c;
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.2f %.2f %.2f", a, b, c);
  return buf;
}

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(q * (v.size() - 1) + 0.5))];
}

double ThreadCpuMs() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return t.tv_sec * 1e3 + t.tv_nsec * 1e-6;
}

}  // namespace

int main(int argc, char** argv) {
  std::string device = "hullcast", pixel_format = "RGB8";
  int width = 320, height = 240;
  double seconds = 10;
  int prefetch_threads = 0, prefetch_ahead = ServeOptions{}.prefetch_ahead;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string k = argv[i], v = argv[i + 1];
    if (k == "--device") device = v;
    else if (k == "--seconds") seconds = std::atof(v.c_str());
    else if (k == "--width") width = std::atoi(v.c_str());
    else if (k == "--height") height = std::atoi(v.c_str());
    else if (k == "--pixel-format") pixel_format = v;
    else if (k == "--prefetch-threads") prefetch_threads = std::atoi(v.c_str());
    else if (k == "--prefetch-ahead") prefetch_ahead = std::atoi(v.c_str());
    else {
      std::fprintf(stderr, "unknown option %s\n", k.c_str());
      return 2;
    }
  }
  SetLogLevels("warn,sim:info");  // sim: the served-views summary at the end
  constexpr int kCameras = 8;
  SimOptions so;  // the latency bench's room: handshake, seed 7
  so.motion = "handshake";
  so.seed = 7;
  so.num_cameras = kCameras;
  so.width = width;
  so.height = height;
  auto studio = Studio::Create(so);
  if (!studio.ok()) {
    std::fprintf(stderr, "%s\n", studio.status().ToString().c_str());
    return 1;
  }

  // Baseline: the renderer alone on this thread (the work a served room frame
  // needs at least), CPU time per room frame.
  double render_ms = 0;
  {
    const int frames = 25;
    const double t0 = ThreadCpuMs();
    for (int k = 0; k < frames; ++k)
      for (int c = 0; c < kCameras; ++c) {
        RenderedView v;
        (void)(*studio)->RenderView(5000 + k, c, &v, /*parallel=*/false);
      }
    render_ms = (ThreadCpuMs() - t0) / frames;
  }

  std::vector<std::string> addresses;
  for (int i = 0; i < kCameras; ++i) addresses.push_back("127.0.0." + std::to_string(58 + i));
  if (Status s = testing::EnsureLoopbackAliases(addresses); !s.ok()) {
    std::fprintf(stderr, "%s\n", s.ToString().c_str());
    return 1;
  }
  StudioFrameSource source(**studio);
  ServeOptions options;
  options.first_address = addresses[0];
  options.device = device;
  options.trigger_clock_hz = 25.0;  // as FromConfig sets it for the studio room
  options.line0_rate_hz = 0;
  options.pixel_format = pixel_format;
  options.prefetch_threads = prefetch_threads;
  options.prefetch_ahead = prefetch_ahead;
  auto server = GvServer::Start(source, options);
  if (!server.ok()) {
    std::fprintf(stderr, "%s\n", server.status().ToString().c_str());
    return 1;
  }
  std::vector<std::unique_ptr<testing::GvClient>> clients;
  testing::GvClient::Config cc;
  cc.pixel_format = pixel_format;
  for (const auto& a : addresses) {
    auto c = testing::GvClient::Open(a, cc);
    if (!c.ok()) {
      std::fprintf(stderr, "%s\n", c.status().ToString().c_str());
      return 1;
    }
    clients.push_back(std::move(c).value());
  }

  std::atomic<bool> stop{false}, measuring{false};
  std::mutex mu;
  std::vector<double> latency_ms;
  std::atomic<uint64_t> triggered{0}, received{0}, incomplete{0};
  const int64_t start_slot = WallNanos() / kPeriodNs + 2;
  std::vector<std::thread> threads;
  for (int i = 0; i < kCameras; ++i) {
    threads.emplace_back([&, i] {  // the capture daemon's trigger thread (TickClock)
      pthread_setname_np(pthread_self(), "bench-trigger");
      for (int64_t n = start_slot; !stop.load(); ++n) {
        const int64_t at = n * kPeriodNs;
        const timespec ts{static_cast<time_t>(at / 1'000'000'000), static_cast<long>(at % 1'000'000'000)};
        while (clock_nanosleep(CLOCK_REALTIME, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
        }
        if (WallNanos() - at > kPeriodNs / 3) continue;  // woke too late: the daemon would not send it either
        if (clients[i]->Trigger().ok() && measuring.load()) triggered.fetch_add(1);
      }
    });
    threads.emplace_back([&, i] {  // the capture daemon's pipeline thread, receive only
      pthread_setname_np(pthread_self(), "bench-receive");
      while (!stop.load()) {
        auto r = clients[i]->Pop(100);
        const int64_t now = WallNanos();
        if (!r.ok() || !measuring.load()) continue;
        if (r->status != ARV_BUFFER_STATUS_SUCCESS) {
          incomplete.fetch_add(1);
          continue;
        }
        // The exposure stamp names the room instant it was triggered for (capture/sync.h ExposureSlotter).
        const int64_t instant = (static_cast<int64_t>(r->timestamp_ns) + 2'000'000) / kPeriodNs * kPeriodNs;
        received.fetch_add(1);
        std::lock_guard<std::mutex> lock(mu);
        latency_ms.push_back((now - instant) * 1e-6);
      }
    });
  }
  // Warm-up: the first triggers start the room clock and fill the render-ahead.
  std::this_thread::sleep_for(std::chrono::seconds(2));  // a bench, not a test: a fixed warm-up is the point
  const std::string load_before = LoadAverage();
  const auto cpu0 = ThreadCpu();
  timespec p0;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &p0);
  const int64_t w0 = MonotonicNanos();
  measuring = true;
  std::this_thread::sleep_for(std::chrono::duration<double>(seconds));  // the measured window: a bench, not a test
  measuring = false;
  const double window_s = (MonotonicNanos() - w0) * 1e-9;
  const auto cpu1 = ThreadCpu();
  timespec p1;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &p1);
  const std::string load_after = LoadAverage();
  stop = true;
  for (auto& t : threads) t.join();
  clients.clear();
  const ServeReport report = (*server)->Report();
  (*server)->Stop();

  std::printf("sim_gv_paced_bench: %d cameras %dx%d %s at 25 fps, device %s, software trigger on the room clock, "
              "%.1f s measured\n",
              kCameras, width, height, pixel_format.c_str(), device.c_str(), window_s);
  std::printf("  load average before %s, after %s (2 cores shared with the other engineers)\n", load_before.c_str(),
              load_after.c_str());
  std::printf("  views: %llu triggered, %llu received complete, %llu incomplete\n",
              static_cast<unsigned long long>(triggered.load()), static_cast<unsigned long long>(received.load()),
              static_cast<unsigned long long>(incomplete.load()));
  std::printf("  trigger -> frame received (per view): p50 %.2f  p99 %.2f  max %.2f ms (n %zu)\n",
              Percentile(latency_ms, 0.5), Percentile(latency_ms, 0.99),
              latency_ms.empty() ? 0.0 : *std::max_element(latency_ms.begin(), latency_ms.end()), latency_ms.size());
  const double process = ((p1.tv_sec - p0.tv_sec) + (p1.tv_nsec - p0.tv_nsec) * 1e-9) / window_s * 100;
  std::printf("  CPU (%% of one core): process %.1f%%\n", process);
  for (const auto& [name, v] : cpu1) {
    const auto it = cpu0.find(name);
    const double s = v.second - (it != cpu0.end() ? it->second.second : 0.0);
    if (s / window_s * 100 >= 0.5) std::printf("    %-16s x%-2d %5.1f%%\n", name.c_str(), v.first, s / window_s * 100);
  }
  std::printf("  baseline, the renderer alone on one thread: %.2f ms per room frame = %.1f%% of one core at 25 fps\n",
              render_ms, render_ms * 25 / 10);
  uint64_t frames = 0;
  for (uint64_t f : report.frames) frames += f;
  std::printf("  served %llu frames\n", static_cast<unsigned long long>(frames));
  return 0;
}
