// Studio rendering speed (issue 3, acceptance 4): frames per second for 8
// cameras at 640×480 and 1920×1080 — posing, skinning, BVH rebuild and every
// view with shading, shadows and noise — beside a baseline in the same process:
// the same images by one rtcIntersect1/rtcOccluded1 call per pixel on one thread
// (no packets, no screen-rectangle culling, no parallelism). Target: ≥ 15 fps at
// 640×480 for 8 cameras.
//
//   build-*/tests/bench/sim/bench_sim [--frames N] [--motion M]
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <ctime>

#include <tbb/global_control.h>

#include "core/clock.h"
#include "simulator/render.h"
#include "simulator/scene.h"
#include "simulator/studio.h"

using namespace hullcast;
using namespace hullcast::sim;

namespace {

struct Figures {
  double fps = 0, baseline_fps = 0;
  double cpu_ms = 0, baseline_cpu_ms = 0;  // process CPU time per frame (all threads)
  double one_thread_ms = 0;                // ours on one thread: wall = CPU, no spinning workers
};

// CPU time of the whole process: on a shared, oversubscribed machine wall-clock
// fps mostly measures the neighbours; CPU-ms per frame says what a frame costs.
double CpuMs() {
  timespec t;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return t.tv_sec * 1e3 + t.tv_nsec * 1e-6;
}

Figures Measure(int width, int height, int frames, int baseline_frames, const std::string& motion) {
  SimOptions o;
  o.width = width;
  o.height = height;
  o.motion = motion;
  auto studio = Studio::Create(o);
  if (!studio.ok()) {
    std::fprintf(stderr, "%s\n", studio.status().ToString().c_str());
    std::exit(1);
  }
  // Warm up (first-touch allocations, Embree's lazy init).
  (void)(*studio)->Render(1000, true, false);
  Stopwatch sw;
  double cpu0 = CpuMs();
  for (int i = 0; i < frames; ++i) {
    auto f = (*studio)->Render(i, true, false);
    if (!f.ok()) std::exit(1);
  }
  Figures out;
  out.fps = frames / (sw.ElapsedMs() / 1000.0);
  out.cpu_ms = (CpuMs() - cpu0) / frames;

  {
    // One worker: the cost of a frame without TBB's idle spinning, which an
    // oversubscribed machine adds to the CPU time of the parallel run.
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    const int n = std::max(2, frames / 5);
    cpu0 = CpuMs();
    for (int i = 0; i < n; ++i) (void)(*studio)->Render(2000 + i, true, false);
    out.one_thread_ms = (CpuMs() - cpu0) / n;
  }
  auto scene = Scene::Create(o);
  Renderer baseline(**scene, (*studio)->cameras(), o);
  sw.Reset();
  cpu0 = CpuMs();
  RenderedView view;
  for (int i = 0; i < baseline_frames; ++i) {
    auto frame = baseline.Build(i, (*scene)->Pose(i / o.frame_rate));
    for (int c = 0; c < (*studio)->num_cameras(); ++c) baseline.RenderViewSingleRay(*frame, c, &view);
  }
  out.baseline_fps = baseline_frames / (sw.ElapsedMs() / 1000.0);
  out.baseline_cpu_ms = (CpuMs() - cpu0) / baseline_frames;
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  int frames = 50;
  std::string motion = "walk";
  for (int i = 1; i + 1 < argc; ++i) {
    if (!std::strcmp(argv[i], "--frames")) frames = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--motion")) motion = argv[++i];
  }
  std::printf("studio rendering, motion %s, 8 cameras, shading + shadow rays + noise, BVH rebuilt per frame\n",
              motion.c_str());
  std::printf("%-11s %12s %18s %8s   %14s %20s %8s   %16s %8s\n", "resolution", "fps (ours)", "fps (single-ray)",
              "ratio", "CPU ms (ours)", "CPU ms (single-ray)", "ratio", "ms (ours, 1 thr)", "ratio");
  for (auto [w, h, n, nb] : {std::tuple{640, 480, frames, std::max(2, frames / 10)},
                             std::tuple{1920, 1080, std::max(4, frames / 5), 2}}) {
    const Figures f = Measure(w, h, n, nb, motion);
    std::printf("%4dx%-6d %12.1f %18.2f %7.1fx   %14.1f %20.1f %7.1fx   %16.1f %7.1fx\n", w, h, f.fps, f.baseline_fps,
                f.fps / f.baseline_fps, f.cpu_ms, f.baseline_cpu_ms, f.baseline_cpu_ms / f.cpu_ms, f.one_thread_ms,
                f.baseline_cpu_ms / f.one_thread_ms);
  }
  std::printf("(fps = wall clock on this machine now; CPU ms = all threads' CPU time per frame; 1 thr = our renderer\n"
              " limited to one thread, whose CPU ms is the work of a frame: on N idle cores it reaches at most\n"
              " N * 1000 / that fps)\n");
  return 0;
}
