// What one instant of the simulated room costs on one thread (issue 6,
// acceptance 7: the cameras render live on the room's host), split by stage:
// posing + skinning (Scene::Pose), the per-instant geometry (normals, bounds,
// light cells, Embree BVH: Renderer::Build), and the 8 shaded views
// (Renderer::RenderView, parallel = false, as the server's render threads
// call it). Thread CPU time, so neighbours on a shared host inflate it less
// than wall time. Baseline in the same process: the same views by one
// rtcIntersect1 / rtcOccluded1 call per pixel (RenderViewSingleRay).
//
// 25 fps means 40 ms per instant: "% of a core" = ms per instant / 40 × 100.
//
//   build/tests/bench/sim/bench_sim_view [--frames N] [--width W --height H] [--motion M]
//                                        [--loop]   (no baseline, for callgrind)
//                                        [--hashes] (instead: one FNV-1a hash of every view's
//                                                    rgb and mask, to diff renderer versions)
#include <time.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "simulator/render.h"
#include "simulator/render_expose.h"
#include "simulator/scene.h"
#include "simulator/studio.h"

using namespace hullcast;
using namespace hullcast::sim;

namespace {

uint64_t Fnv(const cv::Mat& m, uint64_t h = 1469598103934665603ull) {
  for (int y = 0; y < m.rows; ++y) {
    const uint8_t* p = m.ptr<uint8_t>(y);
    for (size_t i = 0; i < m.cols * m.elemSize(); ++i) h = (h ^ p[i]) * 1099511628211ull;
  }
  return h;
}

// Every camera's view of instants 0, 7, 14, ... under several options (noise,
// flicker, distortion, shadows off, an empty stage at the start): what
// "bit-identical images" is checked against when the renderer changes.
int PrintHashes(int frames, int width, int height, const std::string& motion) {
  struct Variant {
    const char* name;
    void (*apply)(SimOptions*);
  };
  const Variant variants[] = {
      {"default", [](SimOptions*) {}},
      {"flicker", [](SimOptions* o) { o->flicker = 0.2; }},
      {"distortion", [](SimOptions* o) { o->distortion = true; }},
      {"no-noise", [](SimOptions* o) { o->noise_sigma = 0; }},
      {"no-shadow-gain", [](SimOptions* o) { o->shadow_strength = 0; o->gain_db = 6; }},
      {"empty-dome", [](SimOptions* o) { o->empty_frames = 10; o->layout = "dome"; o->num_cameras = 5; }},
  };
  for (const Variant& v : variants) {
    SimOptions o;
    o.width = width;
    o.height = height;
    o.motion = motion;
    o.seed = 7;
    v.apply(&o);
    auto studio = Studio::Create(o);
    if (!studio.ok()) return 1;
    for (int f = 0; f < frames; f += 7) {
      for (int c = 0; c < (*studio)->num_cameras(); ++c) {
        RenderedView view;
        if (!(*studio)->RenderView(f, c, &view, /*parallel=*/(f / 7) % 2 == 0).ok()) return 1;
        std::printf("%s %s %dx%d f%03d c%d %016llx %016llx\n", motion.c_str(), v.name, width, height, f, c,
                    static_cast<unsigned long long>(Fnv(view.rgb)), static_cast<unsigned long long>(Fnv(view.mask)));
      }
    }
  }
  return 0;
}

double CpuMs(clockid_t clock) {
  timespec t;
  clock_gettime(clock, &t);
  return t.tv_sec * 1e3 + t.tv_nsec * 1e-6;
}
double ThreadCpuMs() { return CpuMs(CLOCK_THREAD_CPUTIME_ID); }

}  // namespace

int main(int argc, char** argv) {
  int frames = 50, width = 320, height = 240;
  bool loop_only = false, hashes = false;
  std::string motion = "walk";
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--frames") && i + 1 < argc) frames = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--width") && i + 1 < argc) width = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--height") && i + 1 < argc) height = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--motion") && i + 1 < argc) motion = argv[++i];
    else if (!std::strcmp(argv[i], "--loop")) loop_only = true;
    else if (!std::strcmp(argv[i], "--hashes")) hashes = true;
  }
  if (hashes) return PrintHashes(frames, width, height, motion);
  SimOptions o;
  o.width = width;
  o.height = height;
  o.motion = motion;
  auto studio = Studio::Create(o);
  auto scene = Scene::Create(o);
  if (!studio.ok() || !scene.ok()) {
    std::fprintf(stderr, "studio: %s\n", (studio.ok() ? scene.status() : studio.status()).ToString().c_str());
    return 1;
  }
  Renderer renderer(**scene, (*studio)->cameras(), o);
  const int cams = (*studio)->num_cameras();
  std::vector<RenderedView> views(cams);
  {  // warm-up: first-touch allocations, Embree's lazy init
    auto g = renderer.Build(0, (*scene)->Pose(0));
    for (int c = 0; c < cams; ++c) renderer.RenderView(*g, c, true, &views[c], false);
  }
  double pose_ms = 0, build_ms = 0, render_ms = 0;
  const double process0 = CpuMs(CLOCK_PROCESS_CPUTIME_ID);
  for (int i = 0; i < frames; ++i) {
    double t0 = ThreadCpuMs();
    PosedScene posed = (*scene)->Pose(i / o.frame_rate);
    double t1 = ThreadCpuMs();
    auto g = renderer.Build(i, std::move(posed));
    double t2 = ThreadCpuMs();
    for (int c = 0; c < cams; ++c) renderer.RenderView(*g, c, true, &views[c], false);
    double t3 = ThreadCpuMs();
    pose_ms += t1 - t0;
    build_ms += t2 - t1;
    render_ms += t3 - t2;
  }
  // All threads: Embree's builder may use oneTBB workers beside this thread.
  const double process_ms = (CpuMs(CLOCK_PROCESS_CPUTIME_ID) - process0) / frames;
  // Parts of a view: primary rays alone (mask only), and the exposure + noise
  // pass alone (ExposeRow over every pixel of the 8 views).
  double mask_ms = 0, expose_ms = 0;
  {
    auto g = renderer.Build(3, (*scene)->Pose(3 / o.frame_rate));
    const double t0 = ThreadCpuMs();
    for (int i = 0; i < frames; ++i)
      for (int c = 0; c < cams; ++c) renderer.RenderView(*g, c, false, &views[c], false);
    mask_ms = (ThreadCpuMs() - t0) / frames;
    std::vector<float> light(width, 1.0f), r(width, 0.5f), gg(width, 0.5f), b(width, 0.5f);
    std::vector<uint8_t> material(width, 1);
    const float stage_albedo[9] = {0.1f, 0.5f, 0.2f, 0.1f, 0.6f, 0.2f, 0.2f, 0.2f, 0.2f};
    std::vector<float> gauss(65536, 0.25f);
    std::vector<uint8_t> rgb(3 * width);
    const double t1 = ThreadCpuMs();
    for (int i = 0; i < frames; ++i)
      for (int c = 0; c < cams; ++c)
        for (int y = 0; y < height; ++y) {
          ExposeRowArgs row;
          row.n = width;
          row.y = y;
          row.light = light.data();
          row.material = material.data();
          row.r = r.data();
          row.g = gg.data();
          row.b = b.data();
          row.stage_albedo = stage_albedo;
          row.cam_key = 77 + c + i;
          row.exposure = 200;
          row.sigma = 2;
          row.gauss = gauss.data();
          row.rgb = rgb.data();
          ExposeRow(row);
        }
    expose_ms = (ThreadCpuMs() - t1) / frames;
  }
  pose_ms /= frames;
  build_ms /= frames;
  render_ms /= frames;
  const double total = pose_ms + build_ms + render_ms;
  std::printf("simulated room, %d cameras %dx%d, motion %s, %d instants, one thread (thread CPU ms per instant)\n", cams,
              width, height, motion.c_str(), frames);
  std::printf("  pose + skin      %7.2f ms\n  build (BVH ...)  %7.2f ms\n  %d views         %7.2f ms  (%.2f ms/view)\n",
              pose_ms, build_ms, cams, render_ms, render_ms / cams);
  std::printf("    of which: primary rays + mask alone %.2f ms, exposure + noise alone %.2f ms (%s)\n", mask_ms,
              expose_ms, ExposeRowHasAvx512() ? "AVX-512" : "portable");
  std::printf("  process CPU (all threads) per instant %.2f ms\n", process_ms);
  std::printf("  total            %7.2f ms  = %5.1f %% of a core at %.0f fps\n", total,
              total / (1000.0 / o.frame_rate) * 100.0, o.frame_rate);
  if (loop_only) return 0;
  const int nb = std::max(2, frames / 10);
  double base_ms = 0;
  RenderedView view;
  for (int i = 0; i < nb; ++i) {
    auto g = renderer.Build(i, (*scene)->Pose(i / o.frame_rate));
    const double t0 = ThreadCpuMs();
    for (int c = 0; c < cams; ++c) renderer.RenderViewSingleRay(*g, c, &view);
    base_ms += ThreadCpuMs() - t0;
  }
  base_ms /= nb;
  std::printf("baseline (one ray per call, no culling): %d views %.2f ms; ours %.2f ms: %.1fx\n", cams, base_ms,
              render_ms, base_ms / render_ms);
  return 0;
}
