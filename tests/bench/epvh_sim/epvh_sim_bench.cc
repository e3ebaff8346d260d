// EPVH benchmark on the synthetic studio (issue 4, acceptance 5, second
// bullet: "simulated 16 cameras at 1280×1024, one actor: ≤ 8 ms per frame").
// Per frame: the exact masks of `Studio::RenderMask` (not timed: capture makes
// them), contours at 0.5 px (timed, the live path's first recon step, done by
// the capture daemon in the live pipeline), EPVH serial and parallel (best of
// `repeats`, with its stages), and 256³ voxel carving of the same masks over the
// hull's box in the same process (the baseline; best of 2). Wall time and CPU
// time (thread CPU for the serial runs, process CPU for the parallel ones) are
// printed side by side: on a shared machine the wall figure also measures the
// neighbours.
#include <time.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/clock.h"
#include "proto/convert.h"
#include "recon/contours.h"
#include "recon/epvh.h"
#include "recon/worker.h"
#include "simulator/studio.h"
#include "tests/unit/recon/voxel_carving.h"

using namespace hullcast;
using namespace hullcast::recon;

namespace {

double CpuMs(clockid_t id) {
  timespec ts;
  clock_gettime(id, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

struct Run {
  double wall = 1e300, cpu = 0, prepare = 0, rays = 0, walks = 0, faces = 0, topo = 0;
};

Run BestEpvh(const std::vector<EpvhView>& views, bool parallel, int repeats, EpvhResult* last) {
  EpvhOptions o;
  o.parallel = parallel;
  Run best;
  const clockid_t clock = parallel ? CLOCK_PROCESS_CPUTIME_ID : CLOCK_THREAD_CPUTIME_ID;
  for (int r = 0; r < repeats; ++r) {
    const double c0 = CpuMs(clock);
    auto h = ComputeEpvh(views, o);
    const double cpu = CpuMs(clock) - c0;
    if (!h.ok()) {
      std::printf("EPVH failed: %s\n", h.status().ToString().c_str());
      std::exit(1);
    }
    const EpvhSummary& s = h->summary;
    if (s.ms_total < best.wall) {
      best = {s.ms_total, cpu, s.ms_prepare, s.ms_viewing_edges, s.ms_walks, s.ms_faces, s.ms_topology};
    }
    *last = std::move(*h);
  }
  return best;
}

// The live worker's finishing on one frame of the same room: colour from the
// views' JPEGs (made as capture/jpeg.cc does: INTER_AREA downscale, BGR JPEG
// at quality 85) and Draco, printed as the worker's stage times.
void Finishing(const sim::Studio& studio, int index, int downscale) {
  auto frame = studio.Render(index, /*images=*/true, /*truth=*/false);
  if (!frame.ok()) {
    std::printf("finishing: render: %s\n", frame.status().ToString().c_str());
    return;
  }
  std::vector<CameraCalibration> calibration;
  v1::ViewSet set;
  set.set_schema_version(proto::kSchemaVersion);
  set.set_frame_id(uint64_t(index));
  size_t jpeg_bytes = 0;
  for (int c = 0; c < studio.num_cameras(); ++c) {
    calibration.push_back({studio.camera_ids()[c], studio.cameras()[c]});
    cv::Mat mask;
    if (!studio.RenderMask(index, c, &mask).ok()) return;
    auto ct = ExtractContours(mask);
    if (!ct.ok()) return;
    v1::SilhouetteFrame* f = set.add_views();
    f->set_schema_version(proto::kSchemaVersion);
    f->set_camera_id(studio.camera_ids()[c]);
    f->set_camera_index(uint32_t(c));
    f->set_frame_id(uint64_t(index));
    f->set_width(uint32_t(mask.cols));
    f->set_height(uint32_t(mask.rows));
    proto::SilhouetteToProto(ct->silhouette, f);
    cv::Mat bgr, small;
    cv::cvtColor(frame->views[c].rgb, bgr, cv::COLOR_RGB2BGR);
    cv::resize(bgr, small, cv::Size(bgr.cols / downscale, bgr.rows / downscale), 0, 0, cv::INTER_AREA);
    std::vector<uint8_t> jpeg;
    cv::imencode(".jpg", small, jpeg, {cv::IMWRITE_JPEG_QUALITY, 85});
    jpeg_bytes += jpeg.size();
    f->set_jpeg(jpeg.data(), jpeg.size());
    f->set_jpeg_downscale(uint32_t(downscale));
    set.add_expected_camera_ids(studio.camera_ids()[c]);
  }
  for (v1::GeometryEncoding enc : {v1::GEOMETRY_ENCODING_RAW, v1::GEOMETRY_ENCODING_DRACO}) {
    WorkerOptions o;
    o.encoding = enc;
    auto worker = Worker::Create(calibration, o);
    if (!worker.ok()) return;
    double best_colour = 1e300, best_encode = 1e300, best_total = 1e300;
    size_t bytes = 0;
    double best_cpu = 1e300;
    for (int r = 0; r < 3; ++r) {
      const double c0 = CpuMs(CLOCK_PROCESS_CPUTIME_ID);
      auto m = worker->Process(set);
      best_cpu = std::min(best_cpu, CpuMs(CLOCK_PROCESS_CPUTIME_ID) - c0);
      if (!m.ok()) {
        std::printf("finishing: %s\n", m.status().ToString().c_str());
        return;
      }
      int64_t epvh_end = 0, colour_end = 0, encode_end = 0;
      for (const auto& e : m->times().extra()) {
        if (e.stage() == "epvh_topology") epvh_end = e.wall_ns();
        if (e.stage() == "colour") colour_end = e.wall_ns();
        if (e.stage() == "draco_encode") encode_end = e.wall_ns();
      }
      best_colour = std::min(best_colour, (colour_end - epvh_end) * 1e-6);
      if (encode_end) best_encode = std::min(best_encode, (encode_end - colour_end) * 1e-6);
      best_total = std::min(best_total, m->stats().recon_ms());
      bytes = m->ByteSizeLong();
    }
    std::printf("finishing (worker, %s): %d views with JPEG at downscale %d (%zu bytes in all): colour %.1f ms%s, "
                "worker total %.1f ms (process cpu %.1f ms), MeshFrame %zu bytes; %s\n",
                enc == v1::GEOMETRY_ENCODING_DRACO ? "draco" : "raw", studio.num_cameras(), downscale, jpeg_bytes,
                best_colour, enc == v1::GEOMETRY_ENCODING_DRACO ? (", draco encode " + std::to_string(best_encode) + " ms").c_str() : "",
                best_total, best_cpu, bytes, worker->summary().ToString().c_str());
  }
}

}  // namespace

int main(int argc, char** argv) {
  const int frames = argc > 1 ? std::max(1, std::atoi(argv[1])) : 8;
  const int repeats = argc > 2 ? std::max(1, std::atoi(argv[2])) : 5;
  sim::SimOptions so;
  so.motion = argc > 3 ? argv[3] : "dance";
  // The room by default; other rooms for comparison (e.g. the live
  // studio's 8 × 320×240): [cameras] [width] [height] after the motion.
  so.num_cameras = argc > 4 ? std::atoi(argv[4]) : 16;
  so.width = argc > 5 ? std::atoi(argv[5]) : 1280;
  so.height = argc > 6 ? std::atoi(argv[6]) : 1024;
  auto studio = sim::Studio::Create(so);
  if (!studio.ok()) {
    std::printf("studio: %s\n", studio.status().ToString().c_str());
    return 1;
  }
  const std::vector<Camera>& cams = (*studio)->cameras();
  std::printf("epvh_sim_bench: motion %s, %d cameras %dx%d, %d frames (every 7th frame), EPVH best of %d\n",
              so.motion.c_str(), so.num_cameras, so.width, so.height, frames, repeats);
  std::vector<double> serial, parallel, parallel_cpu, serial_cpu, contours_ms, voxel, ratio;
  size_t sum_contour = 0, sum_faces = 0;
  int open = 0;
  for (int f = 0; f < frames; ++f) {
    const int index = 7 * f;  // spread over the motion's cycle
    std::vector<cv::Mat> masks(cams.size());
    for (size_t c = 0; c < cams.size(); ++c) {
      if (Status s = (*studio)->RenderMask(index, int(c), &masks[c]); !s.ok()) {
        std::printf("render: %s\n", s.ToString().c_str());
        return 1;
      }
    }
    std::vector<EpvhView> views;
    size_t contour_vertices = 0;
    const double cc0 = CpuMs(CLOCK_THREAD_CPUTIME_ID);
    Stopwatch cw;
    for (size_t c = 0; c < cams.size(); ++c) {
      auto ct = ExtractContours(masks[c]);
      if (!ct.ok()) {
        std::printf("contours: %s\n", ct.status().ToString().c_str());
        return 1;
      }
      contour_vertices += ct->summary.vertices;
      views.push_back({cams[c], std::move(ct->silhouette)});
    }
    const double ms_contours = cw.ElapsedMs(), cpu_contours = CpuMs(CLOCK_THREAD_CPUTIME_ID) - cc0;
    EpvhResult hull;
    const Run s = BestEpvh(views, false, repeats, &hull);
    const Run p = BestEpvh(views, true, repeats, &hull);
    const EpvhSummary& es = hull.summary;

    Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
    for (const auto& x : hull.mesh.positions) {
      lo = lo.cwiseMin(x);
      hi = hi.cwiseMax(x);
    }
    const Eigen::Vector3d pad = 0.02 * (hi - lo);
    lo -= pad;
    hi += pad;
    double vox = 1e300;
    testing::VoxelGrid g;
    for (int r = 0; r < 2; ++r) {
      Stopwatch vw;
      g = testing::CarveVoxels(cams, masks, lo, hi, 256, true);
      vox = std::min(vox, vw.ElapsedMs());
    }
    open += !(es.closed && es.manifold);
    std::printf(
        "frame %3d: %zu contour vertices (contours %.1f ms, cpu %.1f), %zu output vertices, %zu faces, closed %d "
        "manifold %d\n"
        "    EPVH serial   %.2f ms (cpu %.2f): prepare %.2f, viewing edges %.2f, walks %.2f, faces %.2f, topology %.2f\n"
        "    EPVH parallel %.2f ms (cpu %.2f): prepare %.2f, viewing edges %.2f, walks %.2f, faces %.2f, topology %.2f\n"
        "    voxel carving 256^3 (parallel) %.1f ms, volume %.5g m^3 (EPVH %.5g); ratio voxel/EPVH parallel %.1fx\n",
        index, contour_vertices, ms_contours, cpu_contours, es.output_vertices, es.output_triangles, es.closed,
        es.manifold, s.wall, s.cpu, s.prepare, s.rays, s.walks, s.faces, s.topo, p.wall, p.cpu, p.prepare, p.rays,
        p.walks, p.faces, p.topo, vox, g.volume(), hull.mesh.SignedVolume(), vox / p.wall);
    std::fflush(stdout);
    serial.push_back(s.wall);
    serial_cpu.push_back(s.cpu);
    parallel.push_back(p.wall);
    parallel_cpu.push_back(p.cpu);
    contours_ms.push_back(ms_contours);
    voxel.push_back(vox);
    ratio.push_back(vox / p.wall);
    sum_contour += contour_vertices;
    sum_faces += es.output_triangles;
  }
  std::printf(
      "SUMMARY %s %dx%dx%d, %d frames: mean %zu contour vertices, %zu output faces; medians per frame: contours "
      "%.1f ms, EPVH serial %.2f ms (cpu %.2f), EPVH parallel %.2f ms (cpu %.2f), voxel carving 256^3 %.1f ms, ratio "
      "%.1fx; target <= 8 ms per frame: %s; not closed/manifold frames: %d\n",
      so.motion.c_str(), so.num_cameras, so.width, so.height, frames, sum_contour / frames, sum_faces / frames, Median(contours_ms), Median(serial),
      Median(serial_cpu), Median(parallel), Median(parallel_cpu), Median(voxel), Median(ratio),
      so.num_cameras != 16 || so.width != 1280 || so.height != 1024 ? "(not this room)"
      : std::min(Median(serial), Median(parallel)) <= 8.0            ? "met"
                                                                     : "NOT met",
      open);
  Finishing(**studio, 0, 2);
  return 0;
}
