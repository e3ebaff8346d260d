// Issue 4, acceptance 2: EPVH against the simulator's ground truth. 100 frames
// of three simulated scenes (8 cameras, 640×480, the default room), each frame
// through mask → contours → EPVH (default options: a camera constrains only
// what it sees, recon/epvh.h). Contours: ContourOptions::OutlineBound(), the
// profile that holds a true outline within 0.5 px (recon/contours.h; the
// defaults, 0.5 px Douglas–Peucker both ways at 4× fewer vertices, give
// handshake 0.537 / juggle 0.879 / enter_exit 1.09 px, mean IoU 0.9926 /
// 0.9916 / 0.9855):
//
//   handshake  34 frames, 24..90 step 2: two actors whose right hands touch
//              (the hands meet from 0.9 s to 3.1 s of each 4 s cycle).
//   enter_exit 33 frames, 0..96 step 3: an actor walks in from outside the
//              camera ring; silhouettes are cut by image borders and empty in
//              some views.
//   juggle     33 frames, 0..96 step 3: a club held in a hand (0–0.25 s,
//              0.95–1.25 s, 1.95–2.25 s, ...) and thrown between the hands.
//
// Per frame it asserts:
//  * Closed and manifold: EPVH's own report and an independent AnalyzeTopology.
//  * Ground truth inside the hull, within 0.5 px reprojected. Definition: for a
//    truth vertex X and a camera i in front of which X lies and whose image
//    contains its projection x_i = π_i(X), let H_i be the hull's silhouette in
//    view i (the set of image points whose viewing ray meets the hull mesh) and
//    e_i(X) = 0 if x_i ∈ H_i, else the image distance from x_i to H_i. The
//    truth error of X is max_i e_i(X); every truth vertex of every frame must
//    have error ≤ 0.5 px. Views that do not see X (behind, or outside the
//    image) cannot bound it (and EPVH lets them constrain nothing there).
//    Computed exactly: x_i ∈ H_i is an Embree occlusion ray
//    (recon/finishing.h MeshOccluder) from the
//    camera centre through X over the whole line in front of the camera; the
//    distance to H_i is the distance to the nearest projected rim edge of the
//    hull (an edge whose two faces face opposite ways as seen from camera i;
//    the boundary of a closed mesh's projection lies on those).
//    For vertices with e_i > 0 the test also measures how far x_i is outside
//    the contour polygon EPVH was given, so a failure says whether the input
//    (mask discretisation + simplification) or EPVH put the vertex outside.
//    The input alone can exceed 0.5 px: crack midpoints lie up to 0.5 px (more
//    at corners) inside the true outline of a pixel-centre-sampled mask, and
//    Douglas–Peucker can cut inwards by its tolerance; a contour error in a
//    far view grows by the depth ratio in a near one (enter_exit: 3×).
//  * Exactness (a sharper check of EPVH alone): a truth vertex whose projection
//    lies inside the contour polygon of every view that sees it is inside the
//    exact visual hull of the input, so its viewing ray in every view must meet
//    the hull (slack kExactnessPx).
//  * Hull silhouettes against the true masks: independent pixel-centre
//    rasteriser (recon_test_support), IoU per view; mean over the scene's views
//    and frames ≥ 0.99 (views where both are empty are left out).
//  * Volume against 256³ voxel carving of the same masks over the hull's box
//    (padded 2 %): |V_epvh − V_vox| ≤ A·(√3·h + 0.5·s), where A is the hull's
//    surface area, h the largest voxel edge and s the largest pixel footprint
//    (depth / focal) over cameras and hull vertices. Why: a voxel is counted by
//    its centre, so only voxels the surface crosses can be wrong, each by at
//    most h³; a surface piece of area a with normal n crosses at most
//    a·(|n_x|+|n_y|+|n_z|)/h² ≤ √3·a/h² voxels → |ΔV| ≤ √3·A·h. EPVH uses the
//    contours simplified with 0.5 px tolerance while carving reads the masks,
//    so the two hulls' boundaries may also differ by up to 0.5 px reprojected
//    → at most 0.5·s·A more.
//
// Failing frames are listed; EPVH failures are described in
// /work/notes/epvh_failures.md for the EPVH owner. The assertions hold the
// target of the issue and are not relaxed to the current state.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <string>
#include <unordered_map>
#include <vector>

#include <gtest/gtest.h>

#include "core/clock.h"
#include "core/mesh.h"
#include "recon/contours.h"
#include "recon/epvh.h"
#include "recon/finishing.h"
#include "simulator/studio.h"
#include "tests/unit/recon/recon_test_support.h"
#include "tests/unit/recon/voxel_carving.h"

namespace hullcast::recon {
namespace {

constexpr double kTruthTolerancePx = 0.5;
constexpr double kMeanIouTarget = 0.99;
constexpr int kVoxels = 256;
// Slack of the exactness check: Embree's rays are single precision and EPVH
// jitters contour points by 1e-4 px.
constexpr double kExactnessPx = 0.01;

// Does the half-line from `origin` through `through` meet the mesh?
bool Hits(const MeshOccluder& mesh, const Eigen::Vector3d& origin, const Eigen::Vector3d& through) {
  return mesh.Occluded(origin, (through - origin).normalized(), std::numeric_limits<double>::infinity());
}

double SegmentDistance(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}

// Distance from p to the region bounded by a silhouette (0 inside).
double OutsideDistance(const Silhouette& s, const Eigen::Vector2d& p) {
  if (Contains(s, p)) return 0.0;
  double d = std::numeric_limits<double>::infinity();
  auto ring = [&](const Ring& r) {
    for (size_t k = 0; k < r.size(); ++k) d = std::min(d, SegmentDistance(p, r[k], r[(k + 1) % r.size()]));
  };
  for (const auto& poly : s) {
    ring(poly.outer);
    for (const auto& h : poly.holes) ring(h);
  }
  return d;
}

// Projected rim edges of a closed mesh seen from `camera`: edges whose two faces
// face opposite ways (or one of them edge-on) as seen from the centre.
std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> RimEdges(const TriangleMesh& mesh, const Camera& camera) {
  const Eigen::Vector3d c = camera.Center();
  std::vector<int8_t> facing(mesh.num_faces());
  for (size_t f = 0; f < mesh.num_faces(); ++f) {
    const auto& t = mesh.faces[f];
    const Eigen::Vector3d& a = mesh.positions[t[0].value];
    const Eigen::Vector3d n = (mesh.positions[t[1].value] - a).cross(mesh.positions[t[2].value] - a);
    const double s = n.dot(c - a);
    facing[f] = s > 0 ? 1 : (s < 0 ? -1 : 0);
  }
  std::unordered_map<uint64_t, uint32_t> first;  // undirected edge → first face
  first.reserve(mesh.num_faces() * 2);
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> out;
  for (size_t f = 0; f < mesh.num_faces(); ++f) {
    for (int k = 0; k < 3; ++k) {
      uint32_t a = mesh.faces[f][k].value, b = mesh.faces[f][(k + 1) % 3].value;
      const uint64_t key = (uint64_t(std::min(a, b)) << 32) | std::max(a, b);
      auto [it, fresh] = first.emplace(key, uint32_t(f));
      if (fresh) continue;
      const int8_t s0 = facing[it->second], s1 = facing[f];
      if (s0 * s1 > 0) continue;  // both front or both back: interior of the projection
      const auto pa = camera.Project(mesh.positions[a]), pb = camera.Project(mesh.positions[b]);
      if (pa && pb) out.emplace_back(*pa, *pb);
    }
  }
  return out;
}

struct SceneSpec {
  const char* motion;
  int first, count, step;
};

struct FrameFigures {
  int frame = 0;
  bool epvh_closed_manifold = false, topo_closed_manifold = false;
  size_t contour_vertices = 0, triangles = 0, truth_vertices = 0;
  double truth_worst_px = 0;       // max over vertices of max_i e_i
  double truth_worst_input_px = 0; // at the same samples: outside the contour polygon given to EPVH
  size_t truth_outside = 0;        // vertices with error > tolerance
  double truth_beyond_input_px = 0; // max over vertices of (error − how far outside EPVH's input it is)
  // Vertices inside every input cone (their projection inside the contour
  // polygon of every view that sees them) are inside the exact visual hull of
  // EPVH's input, so their viewing rays must meet the hull: if not, EPVH lost
  // part of its own hull, whatever the discretisation of the masks.
  size_t epvh_misses = 0;
  double epvh_miss_worst_px = 0;
  double iou_sum = 0;
  size_t iou_views = 0;
  double iou_min = 1;
  double v_epvh = 0, v_vox = 0, v_tol = 0;
  double ms_epvh = 0, ms_vox = 0;
  std::string epvh_summary;
  bool bounded_fallback = false;  // EPVH recomputed the frame with bounded cones (recon/epvh.h)
  size_t complement_views = 0;
};

// The contour options under test: OutlineBound(), or (experiments)
// HULLCAST_TRUTH_CONTOURS="offset,tolerance,inward,background_margin[,corner
// offset,corner inward]" with a negative margin turning the background
// constraint off and a corner offset of 0 the corner points.
// HULLCAST_TRUTH_NO_VOXELS skips voxel carving (the volume check then fails).
ContourOptions TruthContourOptions() {
  ContourOptions o = ContourOptions::OutlineBound();
  if (const char* e = std::getenv("HULLCAST_TRUTH_CONTOURS")) {
    double off, tol, in, bg, coff = 0, cin = 0.35;
    if (std::sscanf(e, "%lf,%lf,%lf,%lf,%lf,%lf", &off, &tol, &in, &bg, &coff, &cin) >= 4) {
      o.corner_offset_px = coff;
      o.corner_inward_px = cin;
      o.outward_offset_px = off;
      o.simplify_tolerance_px = tol;
      o.simplify_inward_px = in;
      o.keep_background_outside = bg >= 0;
      if (bg >= 0) o.background_margin_px = bg;
    }
  }
  return o;
}

FrameFigures CheckFrame(const sim::Studio& studio, int frame) {
  FrameFigures ff;
  ff.frame = frame;
  const auto& cams = studio.cameras();
  auto truth = studio.Render(frame, /*images=*/false, /*truth=*/true);
  EXPECT_TRUE(truth.ok()) << truth.status().ToString();
  if (!truth.ok()) return ff;
  std::vector<cv::Mat> masks(cams.size());
  std::vector<EpvhView> views;
  for (size_t c = 0; c < cams.size(); ++c) {
    Status st = studio.RenderMask(frame, int(c), &masks[c]);
    EXPECT_TRUE(st.ok()) << st.ToString();
    auto contours = ExtractContours(masks[c], TruthContourOptions());
    EXPECT_TRUE(contours.ok()) << contours.status().ToString();
    if (!contours.ok()) return ff;
    ff.contour_vertices += contours->summary.vertices;
    views.push_back({cams[c], std::move(contours->silhouette)});
  }
  auto hull = ComputeEpvh(views);
  EXPECT_TRUE(hull.ok()) << hull.status().ToString();
  if (!hull.ok()) return ff;
  const TriangleMesh& mesh = hull->mesh;
  ff.ms_epvh = hull->summary.ms_total;
  ff.triangles = mesh.num_faces();
  ff.epvh_summary = hull->summary.ToString();
  ff.epvh_closed_manifold = hull->summary.closed && hull->summary.manifold;
  ff.bounded_fallback = hull->summary.bounded_fallback;
  ff.complement_views = hull->summary.complement_views;
  const TopologyReport topo = AnalyzeTopology(mesh);
  ff.topo_closed_manifold = topo.closed && topo.manifold && mesh.num_faces() > 0;

  // Silhouette consistency.
  for (size_t c = 0; c < cams.size(); ++c) {
    const cv::Mat raster = testing::RasterizeMesh(mesh, cams[c]);
    if (cv::countNonZero(raster) == 0 && cv::countNonZero(masks[c]) == 0) continue;
    const double iou = testing::ScoreAgainstMask(raster, masks[c]).iou;
    if (const char* dbg = std::getenv("HULLCAST_TRUTH_DEBUG"); dbg && std::atoi(dbg) == frame) {
      std::printf("frame %d cam%02zu: IoU %.4f, hull pixels %d, mask pixels %d\n", frame, c, iou, cv::countNonZero(raster),
                  cv::countNonZero(masks[c]));
    }
    ff.iou_sum += iou;
    ++ff.iou_views;
    ff.iou_min = std::min(ff.iou_min, iou);
  }

  // Ground truth inside the hull (definition in the header comment).
  const TriangleMesh& tm = truth->truth;
  ff.truth_vertices = tm.num_vertices();
  if (mesh.num_faces() > 0) {
    auto occluder = MeshOccluder::Create(mesh);
    EXPECT_TRUE(occluder.ok()) << occluder.status().ToString();
    if (!occluder.ok()) return ff;
    const MeshOccluder& rays = **occluder;
    std::vector<double> worst(tm.num_vertices(), 0.0), worst_input(tm.num_vertices(), 0.0);
    std::vector<double> input_worst(tm.num_vertices(), 0.0);  // max over views of the input-contour distance
    for (size_t c = 0; c < cams.size(); ++c) {
      const Eigen::Vector3d centre = cams[c].Center();
      std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> rim;
      bool rim_done = false;
      for (size_t v = 0; v < tm.num_vertices(); ++v) {
        const Eigen::Vector3d& X = tm.positions[v];
        if ((cams[c].cam_from_world * X).z() <= 0) continue;
        const auto x = cams[c].Project(X);
        if (!x || !cams[c].InImage(*x)) continue;
        input_worst[v] = std::max(input_worst[v], OutsideDistance(views[c].silhouette, *x));
        if (Hits(rays, centre, X)) continue;
        if (!rim_done) {
          rim = RimEdges(mesh, cams[c]);
          rim_done = true;
        }
        double e = std::numeric_limits<double>::infinity();
        for (const auto& [a, b] : rim) e = std::min(e, SegmentDistance(*x, a, b));
        if (e > worst[v]) {
          worst[v] = e;
          worst_input[v] = OutsideDistance(views[c].silhouette, *x);
        }
      }
    }
    size_t worst_vertex = 0;
    for (size_t v = 0; v < tm.num_vertices(); ++v) {
      if (worst[v] > ff.truth_worst_px) {
        ff.truth_worst_px = worst[v];
        ff.truth_worst_input_px = worst_input[v];
        worst_vertex = v;
      }
      ff.truth_outside += worst[v] > kTruthTolerancePx;
      // How much farther the hull misses v than EPVH's input does (its worst
      // view against its worst input offset; a truth vertex outside one
      // view's contour is carved by that view, and shows in any view).
      ff.truth_beyond_input_px = std::max(ff.truth_beyond_input_px, worst[v] - input_worst[v]);
      if (input_worst[v] == 0 && worst[v] > kExactnessPx) {
        ++ff.epvh_misses;
        ff.epvh_miss_worst_px = std::max(ff.epvh_miss_worst_px, worst[v]);
      }
    }
    // HULLCAST_TRUTH_DEBUG=<frame>: how every camera sees that frame's worst vertex.
    if (const char* dbg = std::getenv("HULLCAST_TRUTH_DEBUG"); dbg && std::atoi(dbg) == frame) {
      const Eigen::Vector3d& X = tm.positions[worst_vertex];
      std::printf("frame %d worst truth vertex %zu at (%.4f %.4f %.4f), part %d, error %.3f px\n", frame, worst_vertex,
                  X.x(), X.y(), X.z(), tm.int_attributes.count("part") ? tm.int_attributes.at("part")[worst_vertex] : -1,
                  worst[worst_vertex]);
      for (size_t c = 0; c < cams.size(); ++c) {
        const double z = (cams[c].cam_from_world * X).z();
        const auto x = cams[c].ProjectPinhole(X);
        std::printf("  cam%02zu depth %.3f pixel (%.1f %.1f) in image %d, ray meets hull %d, outside input contour %.3f px, "
                    "mask polygons %zu\n",
                    c, z, x ? x->x() : NAN, x ? x->y() : NAN, x && cams[c].InImage(*x), Hits(rays, cams[c].Center(), X),
                    x ? OutsideDistance(views[c].silhouette, *x) : NAN, views[c].silhouette.size());
        if (x && cams[c].InImage(*x) && OutsideDistance(views[c].silhouette, *x) > 0.25) {
          // The mask around the projection (# foreground), to tell a sub-pixel
          // feature from a contour that cuts inwards.
          const int px = int(std::lround(x->x())), py = int(std::lround(x->y()));
          for (int y = py - 3; y <= py + 3; ++y) {
            std::printf("    ");
            for (int xx = px - 5; xx <= px + 5; ++xx) {
              const bool in = y >= 0 && xx >= 0 && y < masks[c].rows && xx < masks[c].cols && masks[c].at<uint8_t>(y, xx) > 127;
              std::printf("%c", xx == px && y == py ? (in ? '@' : 'o') : (in ? '#' : '.'));
            }
            std::printf("\n");
          }
        }
      }
    }
  } else {
    ff.truth_worst_px = std::numeric_limits<double>::infinity();
    ff.truth_outside = tm.num_vertices();
    ff.truth_beyond_input_px = std::numeric_limits<double>::infinity();
  }

  // Volume against 256³ voxel carving over the hull's box.
  ff.v_epvh = mesh.SignedVolume();
  if (mesh.num_faces() > 0 && !std::getenv("HULLCAST_TRUTH_NO_VOXELS")) {
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
    for (const auto& p : mesh.positions) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    const Eigen::Vector3d pad = 0.02 * (hi - lo);
    lo -= pad;
    hi += pad;
    Stopwatch vw;
    const testing::VoxelGrid grid = testing::CarveVoxels(cams, masks, lo, hi, kVoxels, true);
    ff.ms_vox = vw.ElapsedMs();
    ff.v_vox = grid.volume();
    const double h = ((hi - lo) / kVoxels).maxCoeff();
    double footprint = 0;
    for (const Camera& cam : cams) {
      for (const auto& p : mesh.positions) footprint = std::max(footprint, (cam.cam_from_world * p).z() / cam.K(0, 0));
    }
    ff.v_tol = mesh.SurfaceArea() * (std::sqrt(3.0) * h + 0.5 * footprint);
  }
  return ff;
}

void RunScene(const SceneSpec& spec) {
  sim::SimOptions o;
  o.motion = spec.motion;
  o.seed = 1;
  auto studio = sim::Studio::Create(o);
  ASSERT_TRUE(studio.ok()) << studio.status().ToString();
  std::vector<FrameFigures> all;
  Stopwatch sw;
  for (int k = 0; k < spec.count; ++k) all.push_back(CheckFrame(**studio, spec.first + k * spec.step));

  std::string not_closed, truth_out, volume_off, misses, fallbacks;
  size_t complement_views = 0;
  double iou_sum = 0, iou_min = 1, worst = 0, worst_input = 0, vol_rel_max = 0, vol_over_tol_max = 0;
  double beyond_input = 0;
  double ms_epvh = 0, ms_vox = 0;
  size_t iou_views = 0, outside = 0, contour = 0, tris = 0;
  int worst_frame = -1;
  for (const FrameFigures& f : all) {
    if (!f.epvh_closed_manifold || !f.topo_closed_manifold) not_closed += " " + std::to_string(f.frame);
    if (f.bounded_fallback) fallbacks += " " + std::to_string(f.frame);
    complement_views += f.complement_views;
    if (f.truth_outside > 0) {
      char buf[96];
      std::snprintf(buf, sizeof(buf), " %d(%zu,%.2fpx,input %.2fpx)", f.frame, f.truth_outside, f.truth_worst_px,
                    f.truth_worst_input_px);
      truth_out += buf;
    }
    if (f.epvh_misses > 0) {
      char buf[64];
      std::snprintf(buf, sizeof(buf), " %d(%zu,%.2fpx)", f.frame, f.epvh_misses, f.epvh_miss_worst_px);
      misses += buf;
    }
    const double dv = std::abs(f.v_epvh - f.v_vox);
    if (!(dv <= f.v_tol)) volume_off += " " + std::to_string(f.frame);
    iou_sum += f.iou_sum;
    iou_views += f.iou_views;
    iou_min = std::min(iou_min, f.iou_min);
    if (f.truth_worst_px > worst) {
      worst = f.truth_worst_px;
      worst_input = f.truth_worst_input_px;
      worst_frame = f.frame;
    }
    outside += f.truth_outside;
    beyond_input = std::max(beyond_input, f.truth_beyond_input_px);
    if (f.v_vox > 0) vol_rel_max = std::max(vol_rel_max, dv / f.v_vox);
    if (f.v_tol > 0) vol_over_tol_max = std::max(vol_over_tol_max, dv / f.v_tol);
    ms_epvh += f.ms_epvh;
    ms_vox += f.ms_vox;
    contour += f.contour_vertices;
    tris += f.triangles;
  }
  const double n = double(all.size());
  const double mean_iou = iou_views ? iou_sum / iou_views : 0.0;
  std::printf(
      "[%s] %zu frames (%d..%d step %d), 8 views 640x480: mean contour vertices %.0f, mean triangles %.0f\n"
      "  closed+manifold: %zu/%zu frames; not:%s\n"
      "  truth inside hull: worst %.3f px (frame %d; outside the input contours there: %.3f px), %zu vertex-frames "
      "beyond %.1f px\n"
      "  truth vertices inside every input cone but outside the hull (EPVH lost its own hull):%s\n"
      "  hull silhouette IoU vs true masks: mean %.5f, min %.5f over %zu views\n"
      "  volume vs %d^3 voxel carving: max |dV|/V_vox %.4f, max |dV|/tolerance %.3f\n"
      "  EPVH mean %.1f ms/frame, voxel carving mean %.1f ms/frame; scene wall %.1f s\n"
      "  views constraining only what they see (cut by the border, or empty): %zu; frames recomputed with bounded "
      "cones:%s\n",
      spec.motion, all.size(), spec.first, spec.first + (spec.count - 1) * spec.step, spec.step, contour / n, tris / n,
      all.size() - std::count(not_closed.begin(), not_closed.end(), ' '), all.size(),
      not_closed.empty() ? " none" : not_closed.c_str(), worst, worst_frame, worst_input, outside,
      kTruthTolerancePx, misses.empty() ? " none" : misses.c_str(), mean_iou, iou_min, iou_views, kVoxels, vol_rel_max, vol_over_tol_max, ms_epvh / n, ms_vox / n,
      sw.ElapsedMs() / 1000, complement_views, fallbacks.empty() ? " none" : fallbacks.c_str());
  for (const FrameFigures& f : all) {
    if (std::getenv("HULLCAST_TRUTH_FRAMES")) {  // one line per frame
      std::printf("  frame %d: IoU mean %.4f min %.4f, truth worst %.3f px (input %.3f), complement views %zu%s\n",
                  f.frame, f.iou_views ? f.iou_sum / f.iou_views : 0.0, f.iou_min, f.truth_worst_px,
                  f.truth_worst_input_px, f.complement_views, f.bounded_fallback ? ", bounded fallback" : "");
    }
    if (!f.epvh_closed_manifold || !f.topo_closed_manifold) {
      std::printf("  frame %d not closed/manifold: %s\n", f.frame, f.epvh_summary.c_str());
    }
  }
  std::fflush(stdout);

  const bool truth_met = truth_out.empty(), exact = misses.empty(), iou_met = mean_iou >= kMeanIouTarget,
             volume_met = volume_off.empty();
  std::printf("  issue 4 acceptance 2 targets: closed+manifold %s, truth within %.1f px %s (beyond the input "
              "contours' own offset: worst %.3f px), EPVH exact on its input %s, mean IoU >= %.2f %s, volume %s\n",
              not_closed.empty() ? "met" : "NOT met", kTruthTolerancePx, truth_met ? "met" : "NOT met", beyond_input,
              exact ? "yes" : "NO", kMeanIouTarget, iou_met ? "met" : "NOT met", volume_met ? "met" : "NOT met");
  std::fflush(stdout);

  EXPECT_TRUE(not_closed.empty()) << spec.motion << ": frames not closed and manifold:" << not_closed;
  EXPECT_TRUE(truth_met) << spec.motion << ": frames with truth vertices beyond " << kTruthTolerancePx
                         << " px (frame(vertices, worst, worst outside the input contours)):" << truth_out;
  EXPECT_TRUE(exact) << spec.motion << ": frames where truth vertices inside every input cone are outside "
                     << "the hull (frame(vertices, worst px)):" << misses;
  EXPECT_GE(mean_iou, kMeanIouTarget) << spec.motion;
  EXPECT_TRUE(volume_met) << spec.motion << ": frames whose EPVH volume is off voxel carving by more than "
                          << "the voxel tolerance:" << volume_off;
}

TEST(ReconTruth, HandshakeTwoActorsTouching) { RunScene({"handshake", 24, 34, 2}); }
TEST(ReconTruth, EnterExitActorLeavingTheViews) { RunScene({"enter_exit", 0, 33, 3}); }
TEST(ReconTruth, JuggleHeldAndThrownClub) { RunScene({"juggle", 0, 33, 3}); }

}  // namespace
}  // namespace hullcast::recon
