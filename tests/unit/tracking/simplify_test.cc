#include "tracking/simplify.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "tests/unit/tracking/test_shapes.h"

namespace hullcast::tracking {
namespace {

using testing::Capsule;

TEST(Simplify, KeepsASphereClosedManifoldAndItsVolume) {
  const TriangleMesh sphere = testing::MeshCapsuleUnion({{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), 0.5, 0}}, 0.04);
  const TopologyReport before = AnalyzeTopology(sphere);
  ASSERT_TRUE(before.closed && before.manifold) << before.ToString();
  SimplifyOptions options;
  options.target_edge_length = 0.1;
  auto result = SimplifyToEdgeLength(sphere, options);
  ASSERT_TRUE(result.ok()) << result.status().ToString();
  const TopologyReport after = AnalyzeTopology(result->mesh);
  EXPECT_TRUE(after.closed) << after.ToString();
  EXPECT_TRUE(after.manifold) << after.ToString();
  EXPECT_EQ(after.components, 1u);
  EXPECT_EQ(after.euler_characteristic, 2);
  EXPECT_LT(result->mesh.num_vertices(), sphere.num_vertices() / 3);
  EXPECT_GT(result->average_edge_length, 0.8 * options.target_edge_length);
  EXPECT_LT(result->average_edge_length, 1.6 * options.target_edge_length);
  EXPECT_NEAR(result->mesh.SignedVolume(), sphere.SignedVolume(), 0.05 * sphere.SignedVolume());
  ASSERT_EQ(result->vertex_of_input.size(), sphere.num_vertices());
  for (size_t v = 0; v < sphere.num_vertices(); ++v) {
    ASSERT_TRUE(result->vertex_of_input[v].valid());
    ASSERT_LT(result->vertex_of_input[v].value, result->mesh.num_vertices());
    // A vertex never travels far from the vertex it was merged into.
    EXPECT_LT((sphere.positions[v] - result->mesh.positions[result->vertex_of_input[v].value]).norm(), 0.3);
  }
}

TEST(Simplify, StarStaysOneClosedManifold) {
  const TriangleMesh star = testing::MeshCapsuleUnion(testing::Star(5), 0.03);
  SimplifyOptions options;
  options.target_edge_length = 0.05;
  auto result = SimplifyToEdgeLength(star, options);
  ASSERT_TRUE(result.ok());
  const TopologyReport after = AnalyzeTopology(result->mesh);
  EXPECT_TRUE(after.closed && after.manifold) << after.ToString();
  EXPECT_EQ(after.components, 1u);
  EXPECT_EQ(after.euler_characteristic, 2);
}

TEST(Simplify, LocksBoundaryOfAnOpenMeshAndDoesNotCrashOnNonManifold) {
  TriangleMesh sphere = testing::MeshCapsuleUnion({{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), 0.5, 0}}, 0.05);
  sphere.faces.resize(sphere.faces.size() - 40);  // a hole
  // A fin: a third face on an existing edge (non-manifold edge).
  const Triangle t = sphere.faces[0];
  const VertexId tip = sphere.AddVertex(sphere.position(t[0]) + Eigen::Vector3d(0, 0, 0.3));
  sphere.AddFace(t[0], t[1], tip);
  const TopologyReport before = AnalyzeTopology(sphere);
  SimplifyOptions options;
  options.target_edge_length = 0.12;
  auto result = SimplifyToEdgeLength(sphere, options);
  ASSERT_TRUE(result.ok());
  EXPECT_GT(result->locked_vertices, 0u);
  const TopologyReport after = AnalyzeTopology(result->mesh);
  EXPECT_EQ(after.boundary_edges, before.boundary_edges);
  EXPECT_EQ(after.non_manifold_edges, before.non_manifold_edges);
  EXPECT_LT(result->mesh.num_vertices(), sphere.num_vertices());
}

// A closed prism of `sides` sides with only its two rims as vertices (plus the
// cap centres): long thin side triangles and fan caps, like the cone-face
// strips of an EPVH hull.
TriangleMesh SliverPrism(int sides, double radius, double height) {
  TriangleMesh m;
  for (int ring = 0; ring < 2; ++ring) {
    for (int i = 0; i < sides; ++i) {
      const double a = 2.0 * std::numbers::pi * i / sides;
      m.AddVertex(Eigen::Vector3d(radius * std::cos(a), radius * std::sin(a), ring * height));
    }
  }
  const VertexId bottom = m.AddVertex(Eigen::Vector3d(0, 0, 0));
  const VertexId top = m.AddVertex(Eigen::Vector3d(0, 0, height));
  auto v = [&](int ring, int i) { return VertexId(static_cast<uint32_t>(ring * sides + (i % sides))); };
  for (int i = 0; i < sides; ++i) {
    m.AddFace(v(0, i), v(0, i + 1), v(1, i + 1));
    m.AddFace(v(0, i), v(1, i + 1), v(1, i));
    m.AddFace(bottom, v(0, i + 1), v(0, i));
    m.AddFace(top, v(1, i), v(1, i + 1));
  }
  return m;
}

double SmallestAngleDeg(const TriangleMesh& m, const Triangle& t) {
  double best = 180.0;
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d p = m.position(t[k]);
    const Eigen::Vector3d u = (m.position(t[(k + 1) % 3]) - p).normalized();
    const Eigen::Vector3d w = (m.position(t[(k + 2) % 3]) - p).normalized();
    best = std::min(best, std::acos(std::clamp(u.dot(w), -1.0, 1.0)) * 180.0 / std::numbers::pi);
  }
  return best;
}

TEST(Remesh, TurnsSliversIntoWellShapedTrianglesOfTheTargetLength) {
  const TriangleMesh prism = SliverPrism(240, 0.15, 0.8);
  const TopologyReport before = AnalyzeTopology(prism);
  ASSERT_TRUE(before.closed && before.manifold) << before.ToString();
  size_t input_slivers = 0;
  for (const Triangle& t : prism.faces) input_slivers += SmallestAngleDeg(prism, t) < 10.0 ? 1 : 0;
  ASSERT_GT(input_slivers, prism.num_faces() / 2);

  RemeshOptions options;
  options.target_edge_length = 0.04;
  auto result = RemeshToEdgeLength(prism, options);
  ASSERT_TRUE(result.ok()) << result.status().ToString();
  const TriangleMesh& m = result->mesh;
  const TopologyReport after = AnalyzeTopology(m);
  EXPECT_TRUE(after.closed && after.manifold) << after.ToString();
  EXPECT_EQ(after.components, 1u);
  EXPECT_EQ(after.euler_characteristic, 2);
  EXPECT_GT(result->splits, 0u);
  EXPECT_GT(result->collapses, 0u);
  EXPECT_NEAR(m.SignedVolume(), prism.SignedVolume(), 0.08 * prism.SignedVolume());
  EXPECT_GT(result->average_edge_length, 0.7 * options.target_edge_length);
  EXPECT_LT(result->average_edge_length, 1.4 * options.target_edge_length);
  std::vector<double> angles;
  double longest = 0.0;
  for (const Triangle& t : m.faces) {
    angles.push_back(SmallestAngleDeg(m, t));
    for (int k = 0; k < 3; ++k) longest = std::max(longest, (m.position(t[k]) - m.position(t[(k + 1) % 3])).norm());
  }
  std::sort(angles.begin(), angles.end());
  const double p5 = angles[angles.size() / 20];
  std::printf("prism: %zu -> %zu vertices, %zu splits, %zu collapses, %zu flips, smallest-angle p5 %.1f deg, "
              "longest edge %.3f\n",
              prism.num_vertices(), m.num_vertices(), result->splits, result->collapses, result->flips, p5, longest);
  EXPECT_GT(p5, 15.0);
  EXPECT_LT(longest, 2.0 * options.split_factor * options.target_edge_length);
  ASSERT_EQ(result->vertex_of_input.size(), prism.num_vertices());
  for (size_t v = 0; v < prism.num_vertices(); ++v) {
    ASSERT_TRUE(result->vertex_of_input[v].valid());
    EXPECT_LT((prism.positions[v] - m.positions[result->vertex_of_input[v].value]).norm(),
              2.0 * options.split_factor * options.target_edge_length);
  }
}

TEST(Remesh, KeepsBoundaryAndNonManifoldEdgesAndRejectsBadOptions) {
  TriangleMesh sphere = testing::MeshCapsuleUnion({{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), 0.5, 0}}, 0.05);
  sphere.faces.resize(sphere.faces.size() - 40);  // a hole
  const Triangle t = sphere.faces[0];
  const VertexId tip = sphere.AddVertex(sphere.position(t[0]) + Eigen::Vector3d(0, 0, 0.3));
  sphere.AddFace(t[0], t[1], tip);  // a fin on an existing edge
  const TopologyReport before = AnalyzeTopology(sphere);
  RemeshOptions options;
  options.target_edge_length = 0.1;
  auto result = RemeshToEdgeLength(sphere, options);
  ASSERT_TRUE(result.ok());
  EXPECT_GT(result->locked_vertices, 0u);
  const TopologyReport after = AnalyzeTopology(result->mesh);
  EXPECT_EQ(after.boundary_edges, before.boundary_edges);
  EXPECT_EQ(after.non_manifold_edges, before.non_manifold_edges);

  RemeshOptions bad;
  EXPECT_FALSE(bad.Validate().ok());  // no target length
  bad.target_edge_length = 0.1;
  EXPECT_TRUE(bad.Validate().ok());
  bad.split_factor = 0.9;
  EXPECT_FALSE(bad.Validate().ok());
  bad.split_factor = 2.0;
  bad.collapse_factor = 1.5;
  EXPECT_FALSE(bad.Validate().ok());
  EXPECT_FALSE(RemeshToEdgeLength(TriangleMesh{}, RemeshOptions{}).ok());
}

TEST(Simplify, RejectsInvalidOptions) {
  SimplifyOptions options;
  EXPECT_FALSE(options.Validate().ok());
  options.target_edge_length = 0.1;
  EXPECT_TRUE(options.Validate().ok());
  options.max_edge_factor = 0.5;
  EXPECT_FALSE(options.Validate().ok());
  EXPECT_FALSE(SimplifyToEdgeLength(TriangleMesh{}, SimplifyOptions{}).ok());
}

}  // namespace
}  // namespace hullcast::tracking
