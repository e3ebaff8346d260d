// Issue 7 acceptance 5, online part: the per-frame update of the online
// ε-cover (tracking/tracker.h: features, ICP of every live segment, cover,
// memberships) on frames where nothing new appears (no re-segmentation),
// target ≤ 10 ms with 20 live segments, printed beside the per-frame baseline
// run in the same process on the same frames: static segmentation of every
// frame (§2) plus ids carried by overlap (tracking/frame_matching.h).
//
// Scenes: two analytic stick figures swinging their arms while walking
// (marching-tetrahedra meshes, two resolutions: ~5k and ~13k vertices), and,
// when the simulator and recon are built, EPVH hulls of the simulator's
// dance and handshake. Wall, thread-CPU and process-CPU medians are printed: on a shared
// machine CPU time is the figure to compare; process CPU counts the cover
// and the BVH builds that run on oneTBB worker threads.
//
// Usage: tracking_online_bench [frames] [--no-features]   (default 30 frames per
// scene; --no-features: ICP rejects pairs by normal and distance only, to show
// what the shape diameter / eccentricity tests cost)
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "core/clock.h"
#include "tests/unit/tracking/test_shapes.h"
#include "tracking/convex_segmentation.h"
#include "tracking/frame_matching.h"
#include "tracking/tracker.h"
#ifdef HULLCAST_BENCH_EPVH
#include "tests/integration/tracking_eval/sim_hulls.h"
#endif

namespace {

using namespace hullcast;
using namespace hullcast::tracking;

double ThreadCpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

// All threads of the process: the tracker's cover runs in parallel (oneTBB),
// so the calling thread's CPU time is no longer all of its work.
double ProcessCpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// Two stick figures 1 m apart, walking 1 cm per frame and swinging their
// arms about the shoulders (±17°, one swing per second at 25 fps).
TriangleMesh WalkingPair(int frame, double cell) {
  std::vector<testing::Capsule> parts;
  for (int figure = 0; figure < 2; ++figure) {
    const Eigen::Vector3d offset(0.01 * frame, figure == 0 ? -0.5 : 0.5, 0.0);
    const double swing = 0.3 * std::sin(2.0 * M_PI * frame / 25.0 + figure);
    for (testing::Capsule c : testing::StickFigure()) {
      if (c.part >= 2 && c.part <= 5) {
        const double side = c.part <= 3 ? 1.0 : -1.0;
        const Eigen::Vector3d shoulder(side * 0.18, 0.0, 1.42);
        const Eigen::Matrix3d r = Eigen::AngleAxisd(side * swing, Eigen::Vector3d::UnitX()).toRotationMatrix();
        c.a = shoulder + r * (c.a - shoulder);
        c.b = shoulder + r * (c.b - shoulder);
      }
      c.a += offset;
      c.b += offset;
      c.part += 8 * figure;
      parts.push_back(c);
    }
  }
  return testing::MeshCapsuleUnion(parts, cell);
}

bool g_no_features = false;

void Run(const std::string& name, const std::vector<TriangleMesh>& frames) {
  TrackerOptions options;
  if (g_no_features) options.features.shape_diameter = options.features.eccentricity = false;
  auto tracker = Tracker::Create(options);
  if (!tracker.ok()) {
    std::printf("%s: %s\n", name.c_str(), tracker.status().ToString().c_str());
    return;
  }
  std::vector<double> wall, cpu, pcpu, segs, features, icp, cover;
  size_t resegmented = 0, vertices = 0;
  for (size_t i = 0; i < frames.size(); ++i) {
    const double c0 = ThreadCpuMs(), p0 = ProcessCpuMs();
    Stopwatch w;
    const TrackerFrame f = tracker->Track(frames[i], FrameId(i));
    const double ms = w.ElapsedMs(), cms = ThreadCpuMs() - c0, pms = ProcessCpuMs() - p0;
    vertices += frames[i].num_vertices();
    if (f.summary.resegmented) {
      ++resegmented;
      continue;
    }
    wall.push_back(ms);
    cpu.push_back(cms);
    pcpu.push_back(pms);
    segs.push_back(static_cast<double>(f.summary.live_segments));
    features.push_back(f.summary.ms_features);
    icp.push_back(f.summary.ms_icp);
    cover.push_back(f.summary.ms_cover);
  }
  // Baseline: every frame segmented on its own, ids carried by overlap.
  OverlapIdMatcher matcher;
  std::vector<double> base_wall, base_cpu, base_pcpu;
  SegmentationOptions so;
  so.epsilon = tracker->epsilon();
  for (const TriangleMesh& m : frames) {
    const double c0 = ThreadCpuMs(), p0 = ProcessCpuMs();
    Stopwatch w;
    auto r = SegmentConvex(m, so);
    if (r.ok()) matcher.Match(m.positions, r->primary);
    base_wall.push_back(w.ElapsedMs());
    base_cpu.push_back(ThreadCpuMs() - c0);
    base_pcpu.push_back(ProcessCpuMs() - p0);
  }
  // The ratio compares the work: process CPU (all threads; the cover and
  // Embree's BVH builds run on oneTBB workers) of both.
  const double ours = Median(cpu), base = Median(base_cpu);
  std::printf(
      "%-34s %6zu vertices  live segments %4.0f  online update: wall %7.2f ms  thread-CPU %7.2f ms  process-CPU %7.2f ms "
      "(features %.2f, icp %.2f, cover %.2f wall)  over %zu frames (%zu re-segmented, not counted)\n"
      "%-34s %6s           per-frame baseline:        wall %7.2f ms  thread-CPU %7.2f ms  process-CPU %7.2f ms  "
      "ratio %.1fx (process CPU)  %s\n",
      name.c_str(), frames.empty() ? 0 : vertices / frames.size(), Median(segs), Median(wall), ours, Median(pcpu), Median(features),
      Median(icp), Median(cover), wall.size(), resegmented, "", "", Median(base_wall), base, Median(base_pcpu), Median(pcpu) > 0 ? Median(base_pcpu) / Median(pcpu) : 0.0, testing::LoadAverageText().c_str());
}

}  // namespace

int main(int argc, char** argv) {
  int n = 30;
  for (int i = 1; i < argc; ++i) {
    if (std::string(argv[i]) == "--no-features") {
      g_no_features = true;
    } else {
      n = std::max(3, std::atoi(argv[i]));
    }
  }
  std::printf("online ε-cover update per frame (%s)\n",
              g_no_features ? "ICP pair rejection by normal and distance only" :
                              "ICP pair rejection by normal, distance, shape diameter and eccentricity");
  for (const double cell : {0.055, 0.035}) {
    std::vector<TriangleMesh> frames;
    for (int i = 0; i < n; ++i) frames.push_back(WalkingPair(i, cell));
    Run("two stick figures (cell " + std::to_string(cell).substr(0, 5) + " m)", frames);
  }
#ifdef HULLCAST_BENCH_EPVH
  for (const std::string motion : {"dance", "handshake"}) {
    sim::SimOptions o;
    o.motion = motion;
    auto studio = sim::Studio::Create(o);
    if (!studio.ok()) {
      std::printf("%s: %s\n", motion.c_str(), studio.status().ToString().c_str());
      continue;
    }
    std::vector<TriangleMesh> frames;
    for (int i = 0; i < n; ++i) {
      auto h = eval::MakeSimHull(**studio, i);
      if (h.ok()) frames.push_back(std::move(h->hull));
    }
    Run("EPVH " + motion, frames);
  }
#endif
  return 0;
}
