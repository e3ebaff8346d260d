// Degenerate input (issue 7 acceptance 3): holes, several objects, a tiny
// component, non-manifold faces, inside-out orientation, empty and random
// meshes give warnings and a result, never a crash.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <random>

#include "tests/unit/tracking/test_shapes.h"
#include "tracking/convex_segmentation.h"

namespace hullcast::tracking {
namespace {

using ::testing::HasSubstr;

bool AnyWarning(const SegmentationResult& r, const std::string& text) {
  for (const auto& w : r.summary.warnings) {
    if (w.find(text) != std::string::npos) return true;
  }
  return false;
}

void ExpectEveryVertexHasAPrimary(const TriangleMesh& mesh, const SegmentationResult& r) {
  ASSERT_EQ(r.primary.size(), mesh.num_vertices());
  for (size_t v = 0; v < mesh.num_vertices(); ++v) {
    ASSERT_GE(r.primary[v], 0) << v;
    ASSERT_LT(static_cast<size_t>(r.primary[v]), r.segments.size());
  }
}

TriangleMesh Translated(TriangleMesh m, const Eigen::Vector3d& t) {
  for (auto& p : m.positions) p += t;
  return m;
}

void Append(TriangleMesh& a, const TriangleMesh& b) {
  const uint32_t base = static_cast<uint32_t>(a.num_vertices());
  a.positions.insert(a.positions.end(), b.positions.begin(), b.positions.end());
  for (const Triangle& t : b.faces) {
    a.AddFace(VertexId(t[0].value + base), VertexId(t[1].value + base), VertexId(t[2].value + base));
  }
  a.int_attributes.clear();
}

TEST(DegenerateInput, MeshWithAHole) {
  TriangleMesh mesh = testing::MeshCapsuleUnion(testing::LShape(), 0.03);
  mesh.faces.erase(mesh.faces.begin() + 100, mesh.faces.begin() + 160);
  auto r = SegmentConvex(mesh);
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(AnyWarning(*r, "not closed")) << r->summary.ToString();
  EXPECT_GE(r->segments.size(), 1u);
  // Vertices that lost all their faces are still given a segment.
  ExpectEveryVertexHasAPrimary(mesh, *r);
}

TEST(DegenerateInput, TwoDisjointObjectsGetSeparateSegments) {
  TriangleMesh mesh = testing::MeshCapsuleUnion({{Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0.4, 0, 0), 0.12, 0}}, 0.03);
  const size_t first = mesh.num_vertices();
  Append(mesh, Translated(mesh, Eigen::Vector3d(0, 1.0, 0)));
  auto r = SegmentConvex(mesh);
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(AnyWarning(*r, "2 connected components")) << r->summary.ToString();
  ExpectEveryVertexHasAPrimary(mesh, *r);
  EXPECT_EQ(r->segments.size(), 2u) << r->summary.ToString();
  // No segment spans both objects.
  for (const Segment& s : r->segments) {
    const bool in_first = s.vertices.front().value < first;
    for (const VertexId v : s.vertices) EXPECT_EQ(v.value < first, in_first);
  }
}

TEST(DegenerateInput, TinyComponentIsKeptWithAWarning) {
  TriangleMesh mesh = testing::MeshCapsuleUnion(testing::LShape(), 0.03);
  const TriangleMesh speck = testing::MeshCapsuleUnion(
      {{Eigen::Vector3d(2, 2, 2), Eigen::Vector3d(2, 2, 2), 0.03, 0}}, 0.01);
  const size_t first = mesh.num_vertices();
  Append(mesh, speck);
  auto r = SegmentConvex(mesh);
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(AnyWarning(*r, "too small")) << r->summary.ToString();
  ExpectEveryVertexHasAPrimary(mesh, *r);
  // The speck is its own segment, not merged into the L.
  const int32_t speck_segment = r->primary[first];
  for (size_t v = first; v < mesh.num_vertices(); ++v) EXPECT_EQ(r->primary[v], speck_segment);
  for (size_t v = 0; v < first; ++v) EXPECT_NE(r->primary[v], speck_segment);
}

TEST(DegenerateInput, SingleTinyObject) {
  const TriangleMesh mesh = testing::MeshCapsuleUnion(
      {{Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0, 0, 0), 0.02, 0}}, 0.01);
  SegmentationOptions options;
  options.target_edge_length = 0.05;  // a frame-wide ε far larger than the object
  auto r = SegmentConvex(mesh, options);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->segments.size(), 1u);
  ExpectEveryVertexHasAPrimary(mesh, *r);
  EXPECT_FALSE(r->summary.warnings.empty());
}

TEST(DegenerateInput, NonManifoldCorruptedFrame) {
  TriangleMesh mesh = testing::MeshCapsuleUnion(testing::LShape(), 0.03);
  // Corruption: a fin on an existing edge, a duplicated face and a face with
  // an out-of-range index.
  const Triangle t = mesh.faces[10];
  const VertexId tip = mesh.AddVertex(mesh.position(t[0]) + Eigen::Vector3d(0, 0, 0.2));
  mesh.AddFace(t[0], t[1], tip);
  mesh.faces.push_back(mesh.faces[20]);
  mesh.faces.push_back({VertexId(0), VertexId(1), VertexId(9999999)});
  mesh.int_attributes.clear();
  auto r = SegmentConvex(mesh);
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(AnyWarning(*r, "not manifold")) << r->summary.ToString();
  EXPECT_TRUE(AnyWarning(*r, "out-of-range")) << r->summary.ToString();
  ExpectEveryVertexHasAPrimary(mesh, *r);
}

TEST(DegenerateInput, InsideOutMeshIsFlipped) {
  TriangleMesh mesh = testing::MeshCapsuleUnion(testing::LShape(), 0.03);
  for (Triangle& t : mesh.faces) std::swap(t[1], t[2]);
  auto r = SegmentConvex(mesh);
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(AnyWarning(*r, "inside out")) << r->summary.ToString();
  EXPECT_GE(r->segments.size(), 2u);
  ExpectEveryVertexHasAPrimary(mesh, *r);
}

TEST(DegenerateInput, EmptyAndFacelessMeshes) {
  auto r = SegmentConvex(TriangleMesh{});
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r->segments.empty());
  EXPECT_FALSE(r->summary.warnings.empty());
  TriangleMesh points;
  points.AddVertex(Eigen::Vector3d(0, 0, 0));
  points.AddVertex(Eigen::Vector3d(1, 0, 0));
  auto r2 = SegmentConvex(points);
  ASSERT_TRUE(r2.ok());
  EXPECT_EQ(r2->primary.size(), 2u);
  EXPECT_FALSE(r2->summary.warnings.empty());
}

TEST(DegenerateInput, RandomTriangleSoupsNeverCrash) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> coord(-1.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    TriangleMesh mesh;
    const int n = 4 + static_cast<int>(rng() % 200);
    for (int i = 0; i < n; ++i) mesh.AddVertex(Eigen::Vector3d(coord(rng), coord(rng), coord(rng)));
    const int f = static_cast<int>(rng() % 400);
    for (int i = 0; i < f; ++i) {
      mesh.AddFace(VertexId(rng() % n), VertexId(rng() % n), VertexId(rng() % (n + 2)));  // some out of range
    }
    if (trial % 5 == 0) mesh.positions[0] = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
    auto r = SegmentConvex(mesh);
    ASSERT_TRUE(r.ok()) << trial;
    EXPECT_EQ(r->primary.size(), mesh.num_vertices());
  }
}

TEST(DegenerateInput, InvalidOptionsAreRejected) {
  SegmentationOptions o;
  EXPECT_TRUE(o.Validate().ok());
  o.epsilon = -1.0;
  EXPECT_FALSE(o.Validate().ok());
  o = {};
  o.max_depth = -1;
  EXPECT_FALSE(o.Validate().ok());
  o = {};
  o.interior.cone_rays = 0;
  EXPECT_FALSE(o.Validate().ok());
  o = {};
  o.visibility.max_blocked_fraction = 1.5;
  EXPECT_FALSE(o.Validate().ok());
  EXPECT_FALSE(SegmentConvex(TriangleMesh{}, o).ok());
}

}  // namespace
}  // namespace hullcast::tracking
