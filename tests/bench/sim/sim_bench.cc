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

#include "core/clock.h"
#include "simulator/render.h"
#include "simulator/scene.h"
#include "simulator/studio.h"

using namespace hullcast;
using namespace hullcast::sim;

namespace {

struct Figures {
  double fps = 0, baseline_fps = 0;
};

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
  for (int i = 0; i < frames; ++i) {
    auto f = (*studio)->Render(i, true, false);
    if (!f.ok()) std::exit(1);
  }
  Figures out;
  out.fps = frames / (sw.ElapsedMs() / 1000.0);

  auto scene = Scene::Create(o);
  Renderer baseline(**scene, (*studio)->cameras(), o);
  sw.Reset();
  RenderedView view;
  for (int i = 0; i < baseline_frames; ++i) {
    auto frame = baseline.Build(i, (*scene)->Pose(i / o.frame_rate));
    for (int c = 0; c < (*studio)->num_cameras(); ++c) baseline.RenderViewSingleRay(*frame, c, &view);
  }
  out.baseline_fps = baseline_frames / (sw.ElapsedMs() / 1000.0);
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
  std::printf("%-11s %12s %18s %8s\n", "resolution", "fps (ours)", "fps (single-ray)", "ratio");
  for (auto [w, h, n, nb] : {std::tuple{640, 480, frames, std::max(2, frames / 10)},
                             std::tuple{1920, 1080, std::max(4, frames / 5), 2}}) {
    const Figures f = Measure(w, h, n, nb, motion);
    std::printf("%4dx%-6d %12.1f %18.2f %7.1fx\n", w, h, f.fps, f.baseline_fps, f.fps / f.baseline_fps);
  }
  return 0;
}
