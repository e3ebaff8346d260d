// recon/view_cone.h: the rings one view contributes to EPVH, and the removal
// of hull components no camera sees.
#include "recon/view_cone.h"

#include <gtest/gtest.h>

#include "core/polygon.h"

namespace hullcast::recon {
namespace {

Camera TestCamera(int w = 100, int h = 80) {
  Camera c;
  c.width = w;
  c.height = h;
  c.K << 100, 0, 0.5 * (w - 1), 0, 100, 0.5 * (h - 1), 0, 0, 1;
  return c;
}

Ring Box(double x0, double y0, double x1, double y1) { return {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}}; }

// The semantics under test (the default): a camera constrains only what it sees.
EpvhOptions Frustum() { return EpvhOptions{}; }
EpvhOptions NoJitter() {
  EpvhOptions o = Frustum();
  o.jitter_px = 0;
  return o;
}

// Inside the rings: an odd number of them contain p (they nest: background
// regions ⊃ islands ⊃ their holes).
bool InRings(const ViewCone& cone, const Eigen::Vector2d& p) {
  int n = 0;
  for (const Ring& r : cone.rings) {
    PolygonWithHoles poly;
    poly.outer = r;
    n += Contains(poly, p);
  }
  return n % 2 == 1;
}
// A point in front of the camera projecting to p is inside the cone (a
// complement cone: unless p lies in the in-image background the rings enclose).
bool InCone(const ViewCone& cone, const Eigen::Vector2d& p) { return InRings(cone, p) != cone.complement; }

int Positive(const ViewCone& cone) {
  int n = 0;
  for (const Ring& r : cone.rings) n += SignedArea(r) > 0;
  return n;
}

TEST(ViewCone, SilhouetteInsideTheImageIsItsOwnCone) {
  PolygonWithHoles p;
  p.outer = Box(20, 20, 60, 50);
  p.holes.push_back(Box(30, 30, 40, 40));
  p.Orient();
  const ViewCone cone = BuildViewCone(TestCamera(), {p}, 0, 0, NoJitter());
  EXPECT_TRUE(cone.constrains);
  EXPECT_FALSE(cone.complement);  // sees every object whole: the plain, bounded cone
  ASSERT_EQ(cone.rings.size(), 2u);
  EXPECT_EQ(cone.border_edges, 0u);
  EXPECT_GT(SignedArea(cone.rings[0]), 0);
  EXPECT_LT(SignedArea(cone.rings[1]), 0);
  EXPECT_TRUE(InCone(cone, {25, 25}));
  EXPECT_FALSE(InCone(cone, {35, 35}));  // the hole
  EXPECT_FALSE(InCone(cone, {10, 10}));  // background
  EXPECT_FALSE(InCone(cone, {-50, 40}));  // outside the image: a view that sees every object whole carves it
}

TEST(ViewCone, BorderCutFreesAllBeyondTheImage) {
  // An object cut by the left border over y in [20, 50].
  PolygonWithHoles p;
  p.outer = {{-0.5, 20}, {30, 20}, {30, 50}, {-0.5, 50}};
  p.Orient();
  const ViewCone cone = BuildViewCone(TestCamera(), {p}, 0, 0, NoJitter());
  EXPECT_TRUE(cone.constrains);
  EXPECT_TRUE(cone.complement);
  EXPECT_EQ(cone.border_edges, 1u);
  // One background ring: the image minus the object.
  ASSERT_EQ(cone.rings.size(), 1u);
  EXPECT_EQ(Positive(cone), 0);
  EXPECT_TRUE(InCone(cone, {10, 30}));     // the object
  EXPECT_FALSE(InCone(cone, {10, 10}));    // background beside it
  EXPECT_FALSE(InCone(cone, {80, 70}));
  // Everything beyond the image is free, however far and on any side.
  EXPECT_TRUE(InCone(cone, {-5, 30}));
  EXPECT_TRUE(InCone(cone, {-5, -40}));
  EXPECT_TRUE(InCone(cone, {-1000, 40}));
  EXPECT_TRUE(InCone(cone, {50, -3}));
  EXPECT_TRUE(InCone(cone, {150, 40}));
  // Every ring point lies on the image (no margin box).
  for (const auto& q : cone.rings[0]) {
    EXPECT_GE(q.x(), -0.5);
    EXPECT_LE(q.x(), 99.5);
    EXPECT_GE(q.y(), -0.5);
    EXPECT_LE(q.y(), 79.5);
  }
  // No cone edge runs along the border where the object touches it.
  for (const Ring& r : cone.rings) {
    for (size_t k = 0; k < r.size(); ++k) {
      const auto& a = r[k];
      const auto& b = r[(k + 1) % r.size()];
      const bool on_run = a.x() == -0.5 && b.x() == -0.5 && std::min(a.y(), b.y()) < 50 && std::max(a.y(), b.y()) > 20;
      EXPECT_FALSE(on_run) << a.transpose() << " -> " << b.transpose();
    }
  }
}

TEST(ViewCone, BandAcrossTheImageSplitsTheBackground) {
  // A vertical band from the top to the bottom border, and an island.
  PolygonWithHoles band, island;
  band.outer = {{40, -0.5}, {60, -0.5}, {60, 79.5}, {40, 79.5}};
  band.Orient();
  island.outer = Box(70, 30, 90, 40);
  island.Orient();
  const ViewCone cone = BuildViewCone(TestCamera(), {band, island}, 0, 0, NoJitter());
  EXPECT_TRUE(cone.complement);
  EXPECT_EQ(cone.border_edges, 2u);
  // Two background regions, the island.
  ASSERT_EQ(cone.rings.size(), 3u);
  EXPECT_EQ(Positive(cone), 1);
  EXPECT_TRUE(InCone(cone, {50, 40}));
  EXPECT_TRUE(InCone(cone, {80, 35}));
  EXPECT_FALSE(InCone(cone, {20, 40}));
  EXPECT_FALSE(InCone(cone, {80, 10}));
  EXPECT_TRUE(InCone(cone, {50, -20}));
  EXPECT_TRUE(InCone(cone, {-20, -20}));
  EXPECT_TRUE(InCone(cone, {-20, 40}));
}

TEST(ViewCone, CornerObjectAndHoleOfACutObject) {
  // An object in the top-left corner with a hole (background seen through it).
  PolygonWithHoles p;
  p.outer = {{-0.5, -0.5}, {50, -0.5}, {50, 40}, {-0.5, 40}};
  p.holes.push_back(Box(10, 10, 20, 20));
  p.Orient();
  const ViewCone cone = BuildViewCone(TestCamera(), {p}, 0, 0, NoJitter());
  EXPECT_TRUE(cone.complement);
  EXPECT_TRUE(InCone(cone, {30, 30}));
  EXPECT_FALSE(InCone(cone, {15, 15}));
  EXPECT_FALSE(InCone(cone, {70, 60}));
  EXPECT_TRUE(InCone(cone, {-10, -10}));
  EXPECT_TRUE(InCone(cone, {-10, 60}));
  EXPECT_TRUE(InCone(cone, {70, -10}));
  EXPECT_TRUE(InCone(cone, {120, 60}));
}

TEST(ViewCone, EmptyViewCarvesItsFrustumUnlessSkipped) {
  const ViewCone cone = BuildViewCone(TestCamera(), {}, 0, 0, NoJitter());
  EXPECT_TRUE(cone.constrains);
  EXPECT_TRUE(cone.complement);
  ASSERT_EQ(cone.rings.size(), 1u);  // the image rectangle
  EXPECT_FALSE(InCone(cone, {50, 40}));
  EXPECT_FALSE(InCone(cone, {0, 0}));
  EXPECT_TRUE(InCone(cone, {-3, 40}));
  EXPECT_TRUE(InCone(cone, {50, 83}));
  EpvhOptions skip = NoJitter();
  skip.skip_empty_views = true;
  EXPECT_FALSE(BuildViewCone(TestCamera(), {}, 0, 0, skip).constrains);
}

TEST(ViewCone, ObjectFillingTheImageConstrainsNothing) {
  PolygonWithHoles p;
  p.outer = Box(-0.5, -0.5, 99.5, 79.5);
  const ViewCone cone = BuildViewCone(TestCamera(), {p}, 0, 0, NoJitter());
  EXPECT_TRUE(cone.rings.empty());
  EXPECT_FALSE(cone.constrains);
}

TEST(ViewCone, DistortedBorderIsUndistortedPiecewise) {
  Camera cam = TestCamera(200, 160);
  cam.distortion.coeffs = {-0.2, 0.05, 0, 0, 0, 0, 0, 0};
  PolygonWithHoles p;
  p.outer = {{-0.5, 60}, {50, 60}, {50, 100}, {-0.5, 100}};
  p.Orient();
  const ViewCone cone = BuildViewCone(cam, {p}, 0, 0, NoJitter());
  ASSERT_EQ(cone.rings.size(), 1u);
  // The background ring follows the undistorted (curved) border with many
  // points.
  EXPECT_GT(cone.rings[0].size(), 10u);
  EXPECT_TRUE(InCone(cone, cam.UndistortPixel({25, 80})));
  EXPECT_FALSE(InCone(cone, cam.UndistortPixel({150, 30})));
  EXPECT_FALSE(InCone(cone, cam.UndistortPixel({1, 1})));
  EXPECT_TRUE(InCone(cone, cam.UndistortPixel({-0.5, 0}) + Eigen::Vector2d(-2, 0)));
}

TEST(ViewCone, JitterIsDeterministicAndTiny) {
  PolygonWithHoles p;
  p.outer = {{-0.5, 20}, {30, 20}, {30, 50}, {-0.5, 50}};
  p.Orient();
  const EpvhOptions o = Frustum();
  const ViewCone a = BuildViewCone(TestCamera(), {p}, 3, 17, o), b = BuildViewCone(TestCamera(), {p}, 3, 17, o);
  const ViewCone c = BuildViewCone(TestCamera(), {p}, 0, 0, NoJitter());
  ASSERT_EQ(a.rings.size(), c.rings.size());
  for (size_t r = 0; r < a.rings.size(); ++r) {
    ASSERT_EQ(a.rings[r].size(), c.rings[r].size());
    for (size_t k = 0; k < a.rings[r].size(); ++k) {
      EXPECT_EQ(a.rings[r][k], b.rings[r][k]);
      EXPECT_LE((a.rings[r][k] - c.rings[r][k]).cwiseAbs().maxCoeff(), o.jitter_px);
    }
  }
}

TEST(ViewCone, BoundedConesPushBorderRunsOutOverTheirSpan) {
  PolygonWithHoles p;
  p.outer = {{-0.5, 20}, {30, 20}, {30, 50}, {-0.5, 50}};
  p.Orient();
  EpvhOptions o;
  o.jitter_px = 0;
  o.free_outside_image = false;
  o.skip_empty_views = true;
  const ViewCone cone = BuildViewCone(TestCamera(), {p}, 0, 0, o);
  ASSERT_EQ(cone.rings.size(), 1u);
  EXPECT_TRUE(InCone(cone, {10, 30}));
  EXPECT_TRUE(InCone(cone, {-50, 30}));   // beyond the run, over its span
  EXPECT_FALSE(InCone(cone, {-50, 10}));  // beside that span: carved
  EXPECT_FALSE(InCone(cone, {10, 10}));
  EXPECT_FALSE(BuildViewCone(TestCamera(), {}, 0, 0, o).constrains);  // empty views skipped
}

TEST(ViewCone, DropsComponentsNoCameraSees) {
  Camera cam = TestCamera();  // at the origin, looking along +z
  TriangleMesh mesh;
  auto tetra = [&](const Eigen::Vector3d& c) {
    const uint32_t b = uint32_t(mesh.num_vertices());
    mesh.positions.push_back(c + Eigen::Vector3d(0.1, 0, 0));
    mesh.positions.push_back(c + Eigen::Vector3d(0, 0.1, 0));
    mesh.positions.push_back(c + Eigen::Vector3d(0, 0, 0.1));
    mesh.positions.push_back(c);
    mesh.faces.push_back({VertexId(b), VertexId(b + 1), VertexId(b + 2)});
    mesh.faces.push_back({VertexId(b), VertexId(b + 3), VertexId(b + 1)});
    mesh.faces.push_back({VertexId(b + 1), VertexId(b + 3), VertexId(b + 2)});
    mesh.faces.push_back({VertexId(b + 2), VertexId(b + 3), VertexId(b)});
  };
  tetra({0, 0, 5});    // in view
  tetra({0, 0, -5});   // behind the camera
  tetra({40, 0, 5});   // far outside the image
  EXPECT_EQ(DropUnseenComponents({cam}, mesh), 2u);
  ASSERT_EQ(mesh.num_faces(), 4u);
  EXPECT_EQ(mesh.num_vertices(), 4u);
  for (const auto& p : mesh.positions) EXPECT_GT(p.z(), 4.0);
  EXPECT_EQ(DropUnseenComponents({cam}, mesh), 0u);
}

}  // namespace
}  // namespace hullcast::recon
