// Static convex segmentation (§2.4–2.5) of a ~5,000-vertex closed hull
// (issue 7 acceptance 5: ≤ 30 ms) printed beside a simple baseline run in the
// same process: region growing on vertex normals (Vieira & Shimada style
// surface segmentation), the classic cheap surface-type method. Both report
// the Rand index against the shape's true part labels.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <utility>
#include <deque>
#include <vector>

#include "core/clock.h"
#include "core/mesh.h"
#include "tests/unit/tracking/test_shapes.h"
#include "tracking/convex_segmentation.h"
#include "tracking/mesh_graph.h"
#include "tracking/segmentation_metrics.h"
#include "tracking/simplify.h"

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

double CpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

// Median wall-clock and median CPU milliseconds: the CPU time is the figure
// to compare on a shared machine where other processes steal the cores.
template <typename F>
std::pair<double, double> MedianMs(int runs, F&& f) {
  std::vector<double> ms, cpu;
  for (int i = 0; i < runs; ++i) {
    const Stopwatch w;
    const double c0 = CpuMs();
    f();
    cpu.push_back(CpuMs() - c0);
    ms.push_back(w.ElapsedMs());
  }
  std::sort(ms.begin(), ms.end());
  std::sort(cpu.begin(), cpu.end());
  return {ms[ms.size() / 2], cpu[cpu.size() / 2]};
}

}  // namespace

int main() {
  // The stick figure at a grid cell that gives about 5,000 vertices, like an
  // EPVH hull of one actor.
  // Marching tetrahedra at 2 cm, then simplified to ~5,000 vertices: an EPVH
  // hull of one actor has about that many.
  const TriangleMesh fine = testing::MeshCapsuleUnion(testing::StickFigure(), 0.02);
  SimplifyOptions pre;
  pre.target_edge_length = std::sqrt(2.0 * fine.SurfaceArea() / (std::sqrt(3.0) * 5000.0)) * 0.85;
  SimplifiedMesh coarse = SimplifyToEdgeLength(fine, pre).value();
  TriangleMesh mesh = std::move(coarse.mesh);
  std::vector<int32_t> truth(mesh.num_vertices(), -1);
  for (size_t v = 0; v < fine.num_vertices(); ++v) {
    truth[coarse.vertex_of_input[v].value] = fine.int_attributes.at("part")[v];
  }
  std::printf("mesh: %zu vertices, %zu faces\n", mesh.num_vertices(), mesh.num_faces());

  SegmentationOptions options;
  SegmentationResult result;
  (void)SegmentConvex(mesh, options);  // warm-up (Embree device start)
  const auto ours = MedianMs(15, [&] { result = SegmentConvex(mesh, options).value(); });
  // The first step alone, to see its share of the figure.
  SimplifyOptions simplify_only;
  simplify_only.target_edge_length = std::sqrt(2.0 * mesh.SurfaceArea() / (std::sqrt(3.0) * options.target_vertices));
  const auto simp = MedianMs(15, [&] { (void)SimplifyToEdgeLength(mesh, simplify_only); });
  std::printf("of which simplification %zu -> ~%zu vertices: %.2f ms wall %.2f ms cpu\n", mesh.num_vertices(),
              result.summary.simplified_vertices, simp.first, simp.second);
  std::vector<int32_t> baseline;
  const auto base = MedianMs(15, [&] { baseline = RegionGrowNormals(mesh); });
  int32_t base_regions = 0;
  for (int32_t l : baseline) base_regions = std::max(base_regions, l + 1);

  std::printf("%s\n", result.summary.ToString().c_str());
  std::printf("convex segmentation (visibility): %8.2f ms wall %8.2f ms cpu  segments=%zu  rand=%.3f  purity=%.3f\n",
              ours.first, ours.second, result.segments.size(), RandIndex(result.primary, truth),
              SegmentPurity(result.segments, truth).weighted);
  std::printf("baseline (normal region growing): %8.2f ms wall %8.2f ms cpu  regions=%d   rand=%.3f\n", base.first,
              base.second, base_regions, RandIndex(baseline, truth));
  std::printf("cpu time ratio ours/baseline: %.2f  (target: ours <= 30 ms)\n", ours.second / base.second);
  return 0;
}
