#include "tracking/interior_points.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/unit/tracking/test_shapes.h"
#include "tracking/medial_graph.h"
#include "tracking/point_index.h"
#include "tracking/ray_scene.h"
#include "tracking/simplify.h"

namespace hullcast::tracking {
namespace {

TEST(RayScene, HitsAndOcclusionOnASphere) {
  TriangleMesh sphere = testing::MeshCapsuleUnion({{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), 0.5, 0}}, 0.05);
  auto scene = RayScene::Build(sphere.positions, sphere.faces);
  ASSERT_TRUE(scene.ok());
  EXPECT_EQ(scene->num_triangles(), sphere.num_faces());
  EXPECT_NEAR(scene->FirstHit(Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitX(), 0.0, 10.0), 0.5, 0.01);
  EXPECT_FALSE(std::isfinite(scene->FirstHit(Eigen::Vector3d(2, 0, 0), Eigen::Vector3d::UnitX(), 0.0, 10.0)));
  // From the centre every vertex is visible; from outside the far side is not.
  const Eigen::Vector3d far = sphere.positions[0];
  EXPECT_FALSE(scene->Occluded(Eigen::Vector3d::Zero(), far, 0.01));
  EXPECT_TRUE(scene->Occluded(-3.0 * far, far, 0.01));
  std::vector<uint8_t> blocked;
  scene->OccludedBatch(Eigen::Vector3d::Zero(), sphere.positions, 0.01, blocked);
  EXPECT_EQ(std::count(blocked.begin(), blocked.end(), 1), 0);
}

TEST(InteriorPoints, CapsuleMapsOntoItsAxis) {
  const double r = 0.1;
  const TriangleMesh raw = testing::MeshCapsuleUnion({{Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0.8, 0, 0), r, 0}}, 0.02);
  SimplifyOptions so;
  so.target_edge_length = 0.03;
  TriangleMesh mesh = SimplifyToEdgeLength(raw, so).value().mesh;
  mesh.ComputeVertexNormals();
  auto scene = RayScene::Build(mesh.positions, mesh.faces);
  ASSERT_TRUE(scene.ok());
  const VertexGraph graph = BuildVertexGraph(mesh);
  const InteriorPoints ip = ComputeInteriorPoints(mesh, graph, *scene, InteriorPointOptions{});
  ASSERT_EQ(ip.points.size(), mesh.num_vertices());
  EXPECT_EQ(ip.misses, 0u);
  size_t near_axis = 0, thick_ok = 0, middle = 0;
  for (size_t v = 0; v < mesh.num_vertices(); ++v) {
    const Eigen::Vector3d& p = mesh.positions[v];
    if (p.x() < 0.05 || p.x() > 0.75) continue;  // the cylindrical part
    ++middle;
    const double off_axis = std::hypot(ip.points[v].y(), ip.points[v].z());
    near_axis += off_axis < 0.25 * r ? 1 : 0;
    thick_ok += std::abs(ip.thickness[v] - 2 * r) < 0.2 * r ? 1 : 0;
  }
  ASSERT_GT(middle, 50u);
  EXPECT_GT(near_axis, 0.95 * middle);
  EXPECT_GT(thick_ok, 0.95 * middle);

  // The medial graph is one chain along the axis; rings sit on the surface.
  const PointIndex surface(mesh.positions);
  const MedialGraph mg = BuildMedialGraph(graph, ip, surface, mesh.AverageEdgeLength(), MedialGraphOptions{});
  EXPECT_LT(mg.num_nodes(), mesh.num_vertices() / 4);
  std::vector<uint32_t> comp(mg.num_nodes(), UINT32_MAX);
  std::vector<uint32_t> stack{0};
  comp[0] = 0;
  while (!stack.empty()) {
    const uint32_t x = stack.back();
    stack.pop_back();
    for (uint32_t e = mg.offsets[x]; e < mg.offsets[x + 1]; ++e) {
      if (comp[mg.targets[e]] == UINT32_MAX) {
        comp[mg.targets[e]] = 0;
        stack.push_back(mg.targets[e]);
      }
    }
  }
  EXPECT_EQ(std::count(comp.begin(), comp.end(), UINT32_MAX), 0) << "medial graph is disconnected";
  for (size_t i = 0; i < mg.num_nodes(); ++i) {
    ASSERT_FALSE(mg.rings[i].empty());
    if (mg.nodes[i].x() > 0.1 && mg.nodes[i].x() < 0.7) EXPECT_NEAR(mg.radius[i], r, 0.3 * r);
  }
}

}  // namespace
}  // namespace hullcast::tracking
