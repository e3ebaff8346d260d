// Static convex segmentation (§2.4–2.5) of ~5,000-vertex hulls (issue 7
// acceptance 5: ≤ 30 ms) printed beside a simple baseline run in the same
// process on the same mesh: region growing on vertex normals (Vieira & Shimada
// style surface segmentation), the classic cheap per-frame method. Both report
// the Rand index against the true part labels.
//
// Hulls: an analytic stick figure (marching tetrahedra, well-shaped triangles)
// and real EPVH hulls of the simulator's dance and handshake (rendered masks →
// contours → EPVH), whose long thin triangles are the hard case for the
// remeshing step. Per-stage wall and thread-CPU times are printed: on a shared
// machine the CPU time is the figure to compare.
//
// Usage: tracking_segmentation_bench [runs] [filter]   (default 9 runs per
// hull, median; with a filter only the hulls whose name contains it, e.g.
// "frame 40" to profile one hull under callgrind)
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <deque>
#include <string>
#include <utility>
#include <vector>

#include "core/clock.h"
#include "core/mesh.h"
#include "tests/unit/tracking/test_shapes.h"
#include "tracking/convex_segmentation.h"
#include "tracking/mesh_graph.h"
#include "tracking/segmentation_metrics.h"
#include "tracking/simplify.h"
#ifdef HULLCAST_BENCH_EPVH
#include "tests/integration/tracking_eval/sim_hulls.h"
#endif

namespace {

using namespace hullcast;
using namespace hullcast::tracking;

// Baseline: grow regions from unlabelled seeds across mesh edges while the
// normal stays within 35° of the region's seed normal.
std::vector<int32_t> RegionGrowNormals(TriangleMesh mesh) {
  mesh.ComputeVertexNormals();
  const VertexGraph g = BuildVertexGraph(mesh);
  std::vector<int32_t> label(mesh.num_vertices(), -1);
  int32_t next = 0;
  const double min_cos = std::cos(35.0 * 3.14159265358979 / 180.0);
  std::deque<uint32_t> queue;
  for (uint32_t s = 0; s < mesh.num_vertices(); ++s) {
    if (label[s] >= 0) continue;
    const Eigen::Vector3d n0 = mesh.normals[s];
    label[s] = next;
    queue.push_back(s);
    while (!queue.empty()) {
      const uint32_t v = queue.front();
      queue.pop_front();
      for (uint32_t e = g.offsets[v]; e < g.offsets[v + 1]; ++e) {
        const uint32_t w = g.targets[e];
        if (label[w] < 0 && mesh.normals[w].dot(n0) >= min_cos) {
          label[w] = next;
          queue.push_back(w);
        }
      }
    }
    ++next;
  }
  return label;
}

double ClockMs(clockid_t id) {
  timespec ts{};
  clock_gettime(id, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

struct Timing {
  double wall = 0.0, thread_cpu = 0.0, process_cpu = 0.0;  // medians, ms
};

// Median wall-clock, thread-CPU and process-CPU milliseconds (process CPU
// includes helper threads, e.g. Embree's BVH build workers).
template <typename F>
Timing MedianMs(int runs, F&& f) {
  std::vector<double> wall, cpu, proc;
  for (int i = 0; i < runs; ++i) {
    const Stopwatch w;
    const double c0 = ClockMs(CLOCK_THREAD_CPUTIME_ID), p0 = ClockMs(CLOCK_PROCESS_CPUTIME_ID);
    f();
    cpu.push_back(ClockMs(CLOCK_THREAD_CPUTIME_ID) - c0);
    proc.push_back(ClockMs(CLOCK_PROCESS_CPUTIME_ID) - p0);
    wall.push_back(w.ElapsedMs());
  }
  auto median = [](std::vector<double>& v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  return {median(wall), median(cpu), median(proc)};
}

struct Case {
  std::string name;
  TriangleMesh mesh;
  std::vector<int32_t> truth;
};

// Per-stage medians over the runs' summaries.
struct Stages {
  std::vector<double> wall[6], cpu[6];
  void Add(const SegmentationSummary& s) {
    const double w[6] = {s.ms_simplify, s.ms_interior, s.ms_graph, s.ms_visibility, s.ms_decompose, s.ms_total};
    const double c[6] = {s.cpu_ms_simplify,   s.cpu_ms_interior,  s.cpu_ms_graph,
                         s.cpu_ms_visibility, s.cpu_ms_decompose, s.cpu_ms_total};
    for (int i = 0; i < 6; ++i) {
      wall[i].push_back(w[i]);
      cpu[i].push_back(c[i]);
    }
  }
  void Print() {
    static const char* kNames[6] = {"simplify", "interior points", "medial graph", "visible volumes", "decomposition",
                                    "total"};
    for (int i = 0; i < 6; ++i) {
      std::sort(wall[i].begin(), wall[i].end());
      std::sort(cpu[i].begin(), cpu[i].end());
      std::printf("    %-16s %8.2f ms wall %8.2f ms cpu\n", kNames[i], wall[i][wall[i].size() / 2],
                  cpu[i][cpu[i].size() / 2]);
    }
  }
};

struct Row {
  std::string name;
  size_t vertices;
  Timing ours, base;
};

Row RunCase(const Case& c, int runs) {
  SegmentationOptions options;
  SegmentationResult result;
  (void)SegmentConvex(c.mesh, options);  // warm-up (Embree device start, page faults)
  Stages stages;
  const Timing ours = MedianMs(runs, [&] {
    result = SegmentConvex(c.mesh, options).value();
    stages.Add(result.summary);
  });
  std::vector<int32_t> baseline;
  const Timing base = MedianMs(runs, [&] { baseline = RegionGrowNormals(c.mesh); });
  int32_t base_regions = 0;
  for (int32_t l : baseline) base_regions = std::max(base_regions, l + 1);
  const SegmentationSummary& s = result.summary;
  const TopologyReport topo = AnalyzeTopology(c.mesh);
  std::printf("== %s: %zu vertices, %zu faces%s\n", c.name.c_str(), c.mesh.num_vertices(), c.mesh.num_faces(),
              topo.closed && topo.manifold ? "" : " (not a closed manifold)");
  std::printf("  remeshed: %zu vertices (%zu splits, %zu collapses, %zu flips), edge %.4f m, eps %.4f m, medial nodes %zu, viewpoints %zu, "
              "rays %zu\n",
              s.simplified_vertices, s.splits, s.collapses, s.flips, s.average_edge_length, s.epsilon, s.medial_nodes, s.viewpoints,
              s.rays);
  std::printf("  volumes: %zu rejected, %zu tip volumes, %zu duplicates, %zu cover repeats, %zu vertices filled\n",
              s.rejected_volumes, s.tip_volumes, s.duplicates, s.covered_repeats, s.filled_vertices);
  for (const auto& w : s.warnings) std::printf("  warning: %s\n", w.c_str());
  std::printf("  per stage (median of %d):\n", runs);
  stages.Print();
  std::printf("  convex segmentation (visibility): %8.2f ms wall %8.2f ms cpu (process %8.2f)  segments=%zu  rand=%.3f"
              "  purity=%.3f\n",
              ours.wall, ours.thread_cpu, ours.process_cpu, result.segments.size(), RandIndex(result.primary, c.truth),
              SegmentPurity(result.segments, c.truth).weighted);
  std::printf("  baseline (normal region growing): %8.2f ms wall %8.2f ms cpu (process %8.2f)  regions=%d   "
              "rand=%.3f\n",
              base.wall, base.thread_cpu, base.process_cpu, base_regions, RandIndex(baseline, c.truth));
  return {c.name, c.mesh.num_vertices(), ours, base};
}

}  // namespace

int main(int argc, char** argv) {
  const int runs = argc > 1 ? std::max(1, std::atoi(argv[1])) : 9;
  const std::string filter = argc > 2 ? argv[2] : "";
  std::printf("start: %s\n", testing::LoadAverageText().c_str());
  std::vector<Case> cases;
  {
    // Marching tetrahedra at 2 cm, then simplified to ~5,000 vertices: an
    // EPVH hull of one actor has about that many.
    const TriangleMesh fine = testing::MeshCapsuleUnion(testing::StickFigure(), 0.02);
    SimplifyOptions pre;
    pre.target_edge_length = std::sqrt(2.0 * fine.SurfaceArea() / (std::sqrt(3.0) * 5000.0)) * 0.85;
    SimplifiedMesh coarse = SimplifyToEdgeLength(fine, pre).value();
    Case c{"analytic stick figure", std::move(coarse.mesh), {}};
    c.truth.assign(c.mesh.num_vertices(), -1);
    for (size_t v = 0; v < fine.num_vertices(); ++v) {
      c.truth[coarse.vertex_of_input[v].value] = fine.int_attributes.at("part")[v];
    }
    cases.push_back(std::move(c));
  }
#ifdef HULLCAST_BENCH_EPVH
  // EPVH hulls of the simulator (8 cameras, 640×480).
  for (const auto& [motion, frames] : std::vector<std::pair<std::string, std::vector<int64_t>>>{
           {"dance", {0, 40, 80}}, {"handshake", {0, 50}}}) {
    if (("EPVH " + motion).find(filter) == std::string::npos && filter.find("EPVH " + motion) == std::string::npos &&
        filter.find("frame") == std::string::npos && !filter.empty()) {
      continue;
    }
    sim::SimOptions o;
    o.motion = motion;
    auto studio = sim::Studio::Create(o);
    if (!studio.ok()) {
      std::printf("simulator %s: %s\n", motion.c_str(), studio.status().ToString().c_str());
      continue;
    }
    for (int64_t f : frames) {
      const std::string name = "EPVH " + motion + " frame " + std::to_string(f);
      if (name.find(filter) == std::string::npos) continue;  // not asked for: skip its EPVH too
      auto hull = eval::MakeSimHull(**studio, f);
      if (!hull.ok()) {
        std::printf("EPVH %s frame %ld: %s\n", motion.c_str(), static_cast<long>(f), hull.status().ToString().c_str());
        continue;
      }
      cases.push_back({name, std::move(hull->hull), std::move(hull->labels)});
    }
  }
#endif
  std::vector<Row> rows;
  for (const Case& c : cases) {
    if (c.name.find(filter) != std::string::npos) rows.push_back(RunCase(c, runs));
  }
  std::printf("\nsummary (median of %d runs; target: ours <= 30 ms for a ~5,000-vertex hull; %s)\n", runs,
              testing::LoadAverageText().c_str());
  std::printf("  ours proc: process CPU, all threads (thickness rays are traced on oneTBB workers)\n");
  std::printf("  %-28s %6s %10s %10s %10s %10s %10s %10s\n", "hull", "V", "ours wall", "ours cpu", "ours proc",
              "base wall", "base cpu", "proc ratio");
  for (const Row& r : rows) {
    std::printf("  %-28s %6zu %10.2f %10.2f %10.2f %10.2f %10.2f %10.1f\n", r.name.c_str(), r.vertices, r.ours.wall,
                r.ours.thread_cpu, r.ours.process_cpu, r.base.wall, r.base.thread_cpu,
                r.ours.process_cpu / r.base.process_cpu);
  }
  return 0;
}
