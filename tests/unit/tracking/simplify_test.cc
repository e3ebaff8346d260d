#include "tracking/simplify.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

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
