// EPVH benchmark (issue 4, acceptance 5): per-frame time of the exact visual
// hull on dino-sparse (16 views) and on a synthetic 24-view set with about
// 37,000 contour vertices, each beside 256³ voxel carving of the same masks in
// the same process, so the ratio holds on a noisy machine. Prints contour
// vertices, output faces, ms per stage (best of N) and the ratio.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <ctime>
#include <vector>

#include "core/clock.h"
#include "recon/contours.h"
#include "recon/epvh.h"
#include "tests/unit/recon/recon_test_support.h"
#include "tests/unit/recon/synthetic_scenes.h"
#include "tests/unit/recon/voxel_carving.h"

using namespace hullcast;
using namespace hullcast::recon;

namespace {

// CPU time of the calling thread: on a shared, loaded machine the serial
// run's thread-CPU time is the figure that does not depend on other load.
double ThreadCpuMs() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

// Profiling runs (valgrind --tool=callgrind --toggle-collect=*ComputeEpvh*,
// which counts the calling thread only) take a third argument "profile":
// serial EPVH only, no voxel carving; a size of 0 skips the synthetic set.
// The figures of issue 4 are the default run.
bool g_profile = false;

// EPVH_BENCH_DUMP=prefix writes each set's hull as prefix-<set>-<mode>.off
// (positions at 17 significant digits), so two builds' hulls can be compared
// vertex by vertex (tests/bench/epvh/compare_off.py).
void DumpMesh(const char* name, bool parallel, const TriangleMesh& mesh) {
  const char* prefix = std::getenv("EPVH_BENCH_DUMP");
  if (!prefix) return;
  const std::string path = std::string(prefix) + "-" + name + (parallel ? "-parallel" : "-serial") + ".off";
  FILE* f = std::fopen(path.c_str(), "w");
  if (!f) return;
  std::fprintf(f, "OFF\n%zu %zu 0\n", mesh.positions.size(), mesh.faces.size());
  for (const auto& p : mesh.positions) std::fprintf(f, "%.17g %.17g %.17g\n", p.x(), p.y(), p.z());
  for (const auto& t : mesh.faces) std::fprintf(f, "3 %u %u %u\n", t[0].value, t[1].value, t[2].value);
  std::fclose(f);
  std::printf("    wrote %s (volume %.17g)\n", path.c_str(), mesh.SignedVolume());
}

struct Best {
  double total = 1e300, prepare = 0, rays = 0, walks = 0, faces = 0, topo = 0;
};

void RunSet(const char* name, const std::vector<Camera>& cams, const std::vector<cv::Mat>& masks, int repeats) {
  std::vector<EpvhView> views;
  size_t contour_vertices = 0;
  Stopwatch cw;
  for (size_t i = 0; i < cams.size(); ++i) {
    auto c = ExtractContours(masks[i]);
    if (!c.ok()) {
      std::printf("%s: contours failed: %s\n", name, c.status().ToString().c_str());
      return;
    }
    contour_vertices += c->summary.vertices;
    views.push_back({cams[i], c->silhouette});
  }
  const double ms_contours = cw.ElapsedMs();
  EpvhResult last;
  double best_parallel = 0;
  for (bool parallel : {true, false}) {
    if (parallel && g_profile) continue;
    EpvhOptions opt;
    opt.parallel = parallel;
    // EPVH_BENCH_BOUNDED=1: the bounded cones of free_outside_image = false
    // (the semantics before a camera constrained only what it sees).
    if (const char* b = std::getenv("EPVH_BENCH_BOUNDED"); b && std::atoi(b) != 0) {
      opt.free_outside_image = false;
      opt.skip_empty_views = true;
    }
    // EPVH_BENCH_GRID_PX=x: the walks' edge-grid cell size (pixels), to
    // compare sizes (the hull does not depend on it).
    if (const char* g = std::getenv("EPVH_BENCH_GRID_PX"); g && std::atof(g) > 0) opt.grid_cell_px = std::atof(g);
    Best best;
    std::vector<double> all;
    double best_cpu = 1e300;
    for (int r = 0; r < repeats; ++r) {
      const double cpu0 = ThreadCpuMs();
      auto h = ComputeEpvh(views, opt);
      best_cpu = std::min(best_cpu, ThreadCpuMs() - cpu0);
      if (!h.ok()) {
        std::printf("%s: EPVH failed: %s\n", name, h.status().ToString().c_str());
        return;
      }
      const EpvhSummary& s = h->summary;
      all.push_back(s.ms_total);
      if (s.ms_total < best.total) {
        best = {s.ms_total, s.ms_prepare, s.ms_viewing_edges, s.ms_walks, s.ms_faces, s.ms_topology};
      }
      last = std::move(*h);
    }
    std::sort(all.begin(), all.end());
    const EpvhSummary& s = last.summary;
    DumpMesh(name, parallel, last.mesh);
    std::printf(
        "%s EPVH (%s): %zu views, %zu contour vertices, %zu output vertices, %zu output faces, closed %d manifold %d\n"
        "    best %.2f ms (prepare %.2f, viewing edges %.2f, walks %.2f, faces %.2f, topology %.2f), median %.2f ms "
        "of %d\n",
        name, parallel ? "parallel" : "serial", cams.size(), s.contour_vertices, s.output_vertices,
        s.output_triangles, s.closed, s.manifold, best.total, best.prepare, best.rays, best.walks, best.faces,
        best.topo, all[all.size() / 2], repeats);
    std::printf("    %zu viewing edges, %zu hull vertices (%zu triple), %zu walks in %zu rounds, %zu hull faces\n",
                s.viewing_edges, s.hull_vertices, s.triple_points, s.walks, s.walk_rounds, s.hull_faces);
    if (!parallel) std::printf("    serial thread-CPU best %.2f ms\n", best_cpu);
    if (!parallel && !g_profile) {
      // Voxel carving of the same masks over the hull's box (padded 5 %).
      Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
      for (const auto& p : last.mesh.positions) {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
      }
      const Eigen::Vector3d pad = 0.05 * (hi - lo);
      lo -= pad;
      hi += pad;
      double vox_best = 1e300;
      testing::VoxelGrid g;
      const int vox_repeats = std::max(1, std::min(3, repeats));
      for (int r = 0; r < vox_repeats; ++r) {
        Stopwatch vw;
        g = testing::CarveVoxels(cams, masks, lo, hi, 256, true);
        vox_best = std::min(vox_best, vw.ElapsedMs());
      }
      std::printf("%s voxel carving 256^3 (parallel): best %.1f ms of %d, volume %.6g (EPVH %.6g)\n", name, vox_best,
                  vox_repeats, g.volume(), last.mesh.SignedVolume());
      std::printf("%s ratio voxel carving / EPVH (parallel best): %.1fx   [contours %.1f ms, not in EPVH time]\n",
                  name, vox_best / best_parallel, ms_contours);
    } else if (parallel) {
      best_parallel = best.total;
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  const int repeats = argc > 1 ? std::max(1, std::atoi(argv[1])) : 20;
  g_profile = argc > 3 && std::string(argv[3]) == "profile";
  auto dino = testing::LoadDinoSparse(HULLCAST_SOURCE_DIR);
  if (dino.ok()) {
    std::vector<Camera> cams;
    std::vector<cv::Mat> masks;
    for (const auto& v : *dino) {
      cams.push_back(v.camera);
      masks.push_back(v.mask);
    }
    RunSet("dino-sparse", cams, masks, repeats);
  } else {
    std::printf("dino-sparse: %s (skipped)\n", dino.status().ToString().c_str());
  }
  // 24 views of a blobby figure at high resolution: ≈ 37,000 contour vertices.
  const int size = argc > 2 ? std::atoi(argv[2]) : 3900;  // 3900 px: ≈ 37,000 contour vertices
  if (size <= 0) return 0;
  std::vector<Camera> cams = testing::RingRig(24, 4.0, 20, size * 1.1, size, size);
  std::vector<cv::Mat> masks;
  const testing::Shape figure = testing::BlobbyFigure();
  for (const Camera& c : cams) masks.push_back(testing::RenderMask(figure, c));
  RunSet("synthetic-24", cams, masks, std::max(1, repeats / 2));
  return 0;
}
