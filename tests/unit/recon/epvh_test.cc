// EPVH on synthetic scenes with known answers: the hull contains the object,
// agrees in volume with voxel carving, is identical serial and parallel, and
// handles empty views and objects cut by the image border.
#include <cmath>
#include <random>
#include <set>

#include <gtest/gtest.h>

#include "core/mesh.h"
#include "recon/contours.h"
#include "recon/epvh.h"
#include "recon/epvh_epipolar.h"
#include "recon/predicates.h"
#include "tests/unit/recon/recon_test_support.h"
#include "tests/unit/recon/synthetic_scenes.h"
#include "tests/unit/recon/voxel_carving.h"

namespace hullcast::recon {
namespace {

using testing::Shape;
using testing::Solid;

struct Scene {
  std::vector<Camera> cameras;
  std::vector<cv::Mat> masks;
  std::vector<EpvhView> views;
};

Scene Render(const Shape& shape, std::vector<Camera> cams) {
  Scene s;
  s.cameras = std::move(cams);
  for (const Camera& c : s.cameras) {
    s.masks.push_back(testing::RenderMask(shape, c));
    auto contours = ExtractContours(s.masks.back());
    EXPECT_TRUE(contours.ok());
    s.views.push_back({c, contours->silhouette});
  }
  return s;
}

Shape Sphere(double r) {
  Solid s;
  s.radii = Eigen::Vector3d::Constant(r);
  return {s};
}

TEST(Epvh, SphereHullContainsTheSphereAndMatchesVoxelCarving) {
  const Scene scene = Render(Sphere(0.5), testing::RingRig(8, 3.0, 30, 300, 320, 240));
  auto r = ComputeEpvh(scene.views);
  ASSERT_TRUE(r.ok());
  const TriangleMesh& mesh = r->mesh;
  const TopologyReport topo = AnalyzeTopology(mesh);
  EXPECT_TRUE(topo.closed && topo.manifold && topo.oriented) << topo.ToString();
  EXPECT_EQ(topo.components, 1u);
  EXPECT_EQ(topo.euler_characteristic, 2);
  EXPECT_EQ(r->summary.closed, topo.closed);
  const double v = mesh.SignedVolume();
  const double sphere = 4.0 / 3.0 * M_PI * 0.125;
  EXPECT_GT(v, sphere);        // a visual hull contains the object
  EXPECT_LT(v, 1.35 * sphere);  // 8 views bound it tightly
  // Voxel carving of the same masks: volumes agree within one voxel shell.
  const Eigen::Vector3d lo = Eigen::Vector3d::Constant(-0.8), hi = Eigen::Vector3d::Constant(0.8);
  const testing::VoxelGrid g = testing::CarveVoxels(scene.cameras, scene.masks, lo, hi, 128);
  const double h = 1.6 / 128;
  EXPECT_NEAR(v, g.volume(), mesh.SurfaceArea() * h) << "voxel volume " << g.volume();
  // Silhouette consistency.
  for (size_t i = 0; i < scene.cameras.size(); ++i) {
    const auto score = testing::ScoreAgainstMask(testing::RasterizeMesh(mesh, scene.cameras[i]), scene.masks[i]);
    EXPECT_GE(score.iou, 0.98) << i;
    EXPECT_GE(score.precision, 0.99) << i;
  }
}

TEST(Epvh, SerialAndParallelGiveTheSameMesh) {
  const Scene scene = Render(testing::BlobbyFigure(), testing::RingRig(10, 4.0, 20, 400, 320, 320));
  EpvhOptions serial;
  serial.parallel = false;
  auto a = ComputeEpvh(scene.views, serial);
  auto b = ComputeEpvh(scene.views);
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_EQ(a->mesh.positions.size(), b->mesh.positions.size());
  ASSERT_EQ(a->mesh.faces.size(), b->mesh.faces.size());
  for (size_t i = 0; i < a->mesh.faces.size(); ++i) EXPECT_EQ(a->mesh.faces[i], b->mesh.faces[i]);
  for (size_t i = 0; i < a->mesh.positions.size(); ++i) EXPECT_EQ(a->mesh.positions[i], b->mesh.positions[i]);
  EXPECT_TRUE(a->summary.closed && a->summary.manifold);
}

TEST(Epvh, EmptyViewCarvesItsFrustumOrIsSkipped) {
  Scene scene = Render(Sphere(0.4), testing::RingRig(6, 3.0, 25, 250, 200, 200));
  auto full = ComputeEpvh(scene.views);
  std::vector<EpvhView> without(scene.views.begin() + 1, scene.views.end());
  auto fewer = ComputeEpvh(without);
  scene.views[0].silhouette.clear();
  // By default a working camera that sees nothing says that nothing is in its
  // frustum: the sphere is in it, so the hull is empty.
  auto blind = ComputeEpvh(scene.views);
  EpvhOptions skip;
  skip.skip_empty_views = true;  // a failed camera
  auto skipped = ComputeEpvh(scene.views, skip);
  ASSERT_TRUE(full.ok() && fewer.ok() && blind.ok() && skipped.ok());
  EXPECT_EQ(blind->summary.empty_views, 1u);
  EXPECT_EQ(blind->summary.complement_views, 1u);
  EXPECT_FALSE(blind->summary.bounded_fallback) << blind->summary.ToString();
  EXPECT_EQ(blind->mesh.num_faces(), 0u) << blind->summary.ToString();
  EXPECT_FALSE(blind->summary.warnings.empty());
  // Skipped: the same hull as without the view (up to the sub-micro-pixel
  // jitter, which depends on the view's index).
  EXPECT_EQ(skipped->summary.empty_views, 1u);
  EXPECT_NEAR(double(skipped->mesh.num_faces()), double(fewer->mesh.num_faces()), 0.02 * fewer->mesh.num_faces());
  EXPECT_NEAR(skipped->mesh.SignedVolume(), fewer->mesh.SignedVolume(), 1e-6 * fewer->mesh.SignedVolume());
  EXPECT_GE(skipped->mesh.SignedVolume(), full->mesh.SignedVolume() - 1e-12);
  // Bounded cones without skipping: an empty silhouette empties the hull.
  EpvhOptions strict;
  strict.free_outside_image = false;
  auto empty = ComputeEpvh(scene.views, strict);
  ASSERT_TRUE(empty.ok());
  EXPECT_EQ(empty->mesh.num_faces(), 0u);
}

TEST(Epvh, EmptyViewCarvesOnlyItsFrustum) {
  // A camera that looks away from the object sees nothing; its frustum holds
  // none of the object, so the hull is the one without it.
  std::vector<Camera> cams = testing::RingRig(6, 3.0, 25, 250, 200, 200);
  Scene scene = Render(Sphere(0.4), cams);
  auto base = ComputeEpvh(scene.views);
  Camera away = testing::LookAtCamera({0, -3, 0.5}, {0, -6, 0.5}, 250, 200, 200);
  scene.views.push_back({away, {}});
  auto r = ComputeEpvh(scene.views);
  ASSERT_TRUE(base.ok() && r.ok());
  EXPECT_EQ(r->summary.complement_views, 1u);
  EXPECT_FALSE(r->summary.bounded_fallback) << r->summary.ToString();
  EXPECT_TRUE(r->summary.closed && r->summary.manifold) << r->summary.ToString();
  EXPECT_NEAR(r->mesh.SignedVolume(), base->mesh.SignedVolume(), 1e-6 * base->mesh.SignedVolume());
}

TEST(Epvh, HoleOutsideItsOuterRingIsIgnoredAndCounted) {
  // An invalid silhouette (a hole beside its outer ring, not inside it) would
  // turn the cone inside out around the hole; it is ignored and counted, and
  // the hull equals the one without the hole.
  Scene scene = Render(Sphere(0.4), testing::RingRig(6, 3.0, 25, 250, 200, 200));
  auto clean = ComputeEpvh(scene.views);
  ASSERT_TRUE(clean.ok());
  ASSERT_FALSE(scene.views[0].silhouette.empty());
  Ring hole;
  for (int i = 0; i < 6; ++i) hole.emplace_back(10 + 5 * std::cos(-i * M_PI / 3), 10 + 5 * std::sin(-i * M_PI / 3));
  scene.views[0].silhouette[0].holes.push_back(hole);
  auto r = ComputeEpvh(scene.views);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->summary.invalid_holes, 1u);
  EXPECT_TRUE(r->summary.closed && r->summary.manifold) << r->summary.ToString();
  EXPECT_EQ(r->mesh.num_faces(), clean->mesh.num_faces());
  EXPECT_NEAR(r->mesh.SignedVolume(), clean->mesh.SignedVolume(), 1e-9 * clean->mesh.SignedVolume());
}

TEST(Epvh, NoSilhouettesGiveAnEmptyMeshNotAnError) {
  std::vector<EpvhView> views;
  for (const Camera& c : testing::RingRig(4, 3, 20, 200, 100, 100)) views.push_back({c, {}});
  auto r = ComputeEpvh(views);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->mesh.num_faces(), 0u);
  EXPECT_FALSE(r->summary.warnings.empty());
  auto none = ComputeEpvh({});
  ASSERT_TRUE(none.ok());
  EXPECT_EQ(none->mesh.num_faces(), 0u);
}

TEST(Epvh, ObjectCutByTheBorderCreatesNoBorderFaces) {
  std::vector<Camera> cams = testing::RingRig(8, 3.0, 30, 260, 240, 240);
  // A zoomed-in camera that sees the object cut by its left and top borders.
  Camera zoom = testing::LookAtCamera({0, -3, 0.5}, {0.25, 0, 0.3}, 700, 240, 240);
  cams.push_back(zoom);
  const Scene scene = Render(testing::BlobbyFigure(), cams);
  auto contours = ExtractContours(scene.masks.back());
  ASSERT_TRUE(contours.ok());
  ASSERT_GT(contours->summary.border_edges, 0u);
  auto r = ComputeEpvh(scene.views);
  ASSERT_TRUE(r.ok());
  EXPECT_GT(r->summary.border_edges, 0u);
  const TopologyReport topo = AnalyzeTopology(r->mesh);
  EXPECT_TRUE(topo.closed && topo.manifold) << topo.ToString();
  // The zoomed view constrains only what it sees (a complement cone): the
  // hull continues past its border, where the other views bound it.
  EXPECT_EQ(r->summary.complement_views, 1u);
  EXPECT_FALSE(r->summary.bounded_fallback) << r->summary.ToString();
  size_t outside = 0;
  for (const auto& p : r->mesh.positions) {
    const auto px = zoom.Project(p);
    ASSERT_TRUE(px.has_value());
    outside += !zoom.InImage(*px);
  }
  EXPECT_GT(outside, 0u);
  // Adding the cut view only removes volume.
  std::vector<EpvhView> without(scene.views.begin(), scene.views.end() - 1);
  auto base = ComputeEpvh(without);
  ASSERT_TRUE(base.ok());
  EXPECT_LE(r->mesh.SignedVolume(), base->mesh.SignedVolume() * (1 + 1e-9));
}

TEST(Epvh, RejectsInvalidOptionsAndCameras) {
  EpvhOptions o;
  EXPECT_TRUE(o.Validate().ok());
  o.grid_cell_px = 0;
  EXPECT_FALSE(o.Validate().ok());
  EXPECT_FALSE(ComputeEpvh({}, o).ok());
  Camera bad;
  EXPECT_FALSE(ComputeEpvh({{bad, {}}}).ok());
}

// The epipolar index finds exactly the contour edges a half-line from the
// epipole crosses (brute force with orientation predicates), for epipoles far
// outside (sector keys), inside the polygon and near it (full-turn keys).
TEST(EpvhEpipolar, BinsFindExactlyTheCrossedEdges) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  for (int poly = 0; poly < 6; ++poly) {
    // A star-shaped ring around (300, 200) (counter-clockwise), plus a square hole.
    std::vector<Eigen::Vector2d> pts;
    std::vector<uint32_t> next;
    const int n = 20 + 15 * poly;
    for (int k = 0; k < n; ++k) {
      const double a = 2 * M_PI * k / n, r = 60 + 80 * uni(rng);
      pts.emplace_back(300 + r * std::cos(a), 200 + r * std::sin(a));
      next.push_back(uint32_t((k + 1) % n));
    }
    const Eigen::Vector2d hole[4] = {{290, 190}, {290, 210}, {310, 210}, {310, 190}};
    for (int k = 0; k < 4; ++k) {
      pts.push_back(hole[k]);
      next.push_back(uint32_t(n + (k + 1) % 4));
    }
    for (const Eigen::Vector2d e : {Eigen::Vector2d(-900, 150), Eigen::Vector2d(300, 2000),
                                    Eigen::Vector2d(300, 230), Eigen::Vector2d(400 + 30 * poly, 180)}) {
      epvh::EpipolarBins bins;
      size_t collinear = 0;
      epvh::BuildEpipolarBins(pts, next, 100, e, bins, collinear);
      if (e.x() < -500 || e.y() > 1000) EXPECT_TRUE(bins.sector);
      if (e == Eigen::Vector2d(300, 230)) EXPECT_FALSE(bins.sector);
      for (int trial = 0; trial < 3000; ++trial) {
        const double ang = 2 * M_PI * uni(rng);
        const Eigen::Vector2d d(std::cos(ang), std::sin(ang));
        std::set<uint32_t> expected, found;
        bool near_vertex = false;
        for (uint32_t k = 0; k < pts.size(); ++k) {
          const Eigen::Vector2d& a = pts[k];
          const Eigen::Vector2d& b = pts[next[k]];
          const Eigen::Vector2d ua = (a - e).normalized(), ub = (b - e).normalized();
          near_vertex |= std::abs(d.x() * ua.y() - d.y() * ua.x()) < 1e-9 && d.dot(ua) > 0;
          near_vertex |= std::abs(d.x() * ub.y() - d.y() * ub.x()) < 1e-9 && d.dot(ub) > 0;
          const int sa = Orient2dSign(e, e + d, a), sb = Orient2dSign(e, e + d, b);
          if ((sa > 0) == (sb > 0)) continue;
          const Eigen::Vector2d ab = b - a;
          const double s = ((a - e).x() * ab.y() - (a - e).y() * ab.x()) / (d.x() * ab.y() - d.y() * ab.x());
          if (s > 0) expected.insert(100 + k);
        }
        if (near_vertex) continue;
        double key;
        if (bins.Key(d, key)) {
          const int b = bins.Bin(key);
          for (uint32_t i = bins.start[b]; i < bins.start[b + 1]; ++i) {
            if (epvh::EpipolarBins::Crosses(bins.items[i], key)) found.insert(bins.items[i].face);
          }
        }
        ASSERT_EQ(found, expected) << "polygon " << poly << " epipole " << e.transpose() << " direction "
                                   << d.transpose();
        // A half-line that crosses nothing from an epipole is inside iff the epipole is.
        if (expected.empty() && !bins.sector) {
          PolygonWithHoles p;
          p.outer.assign(pts.begin(), pts.begin() + n);
          p.holes.push_back({hole[0], hole[1], hole[2], hole[3]});
          EXPECT_EQ(bins.epipole_inside, Contains(p, e));
        }
      }
    }
  }
}

}  // namespace
}  // namespace hullcast::recon
