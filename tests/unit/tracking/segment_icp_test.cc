#include "tracking/segment_icp.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "tests/unit/tracking/test_shapes.h"

namespace hullcast::tracking {
namespace {

struct Cloud {
  std::vector<Eigen::Vector3d> points, normals;
};

Cloud Transformed(const TriangleMesh& mesh, const Rigid3d& T) {
  Cloud c;
  for (size_t v = 0; v < mesh.num_vertices(); ++v) {
    c.points.push_back(T * mesh.positions[v]);
    c.normals.push_back(T.rotation * mesh.normals[v]);
  }
  return c;
}

TEST(SegmentIcp, RecoversASmallRigidMotionAndFindsLostPoints) {
  TriangleMesh limb = testing::MeshCapsuleUnion(testing::LShape(), 0.03);
  limb.ComputeVertexNormals();
  Rigid3d motion;
  motion.rotation = Eigen::AngleAxisd(0.08, Eigen::Vector3d(0.3, 1.0, 0.2).normalized()).toRotationMatrix();
  motion.translation = Eigen::Vector3d(0.02, -0.015, 0.01);
  const Cloud source = Transformed(limb, Rigid3d{});
  const Cloud target = Transformed(limb, motion);
  const PointIndex index(target.points);
  auto r = AlignSegment(source.points, source.normals, target.points, target.normals, index, Rigid3d{}, IcpOptions{});
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_TRUE(r->converged);
  EXPECT_LT(r->rms, 1e-4);
  EXPECT_LT((r->target_from_source.translation - motion.translation).norm(), 1e-4);
  EXPECT_LT(Eigen::AngleAxisd(r->target_from_source.rotation * motion.rotation.transpose()).angle(), 1e-4);

  // Half of the target missing (occluded, merged away): those points are lost.
  Cloud half;
  for (size_t i = 0; i < target.points.size(); ++i) {
    if (limb.positions[i].x() < 0.3) {
      half.points.push_back(target.points[i]);
      half.normals.push_back(target.normals[i]);
    }
  }
  const PointIndex half_index(half.points);
  const std::vector<uint8_t> lost = LostPoints(source.points, motion, half_index, 0.05);
  size_t expected = 0, got = 0;
  for (size_t i = 0; i < lost.size(); ++i) {
    got += lost[i];
    expected += limb.positions[i].x() > 0.36 ? 1 : 0;  // well past the cut (ε = 0.05)
  }
  EXPECT_GE(got, expected);
  EXPECT_LT(got, source.points.size() / 2);
}

TEST(SegmentIcp, RejectsBadInput) {
  const std::vector<Eigen::Vector3d> pts = {{0, 0, 0}, {1, 0, 0}};
  const PointIndex index(pts);
  EXPECT_FALSE(AlignSegment(pts, {}, pts, pts, index, Rigid3d{}, IcpOptions{}).ok());
  EXPECT_FALSE(AlignSegment(pts, pts, pts, pts, index, Rigid3d{}, IcpOptions{}).ok());  // too few pairs
  IcpOptions bad;
  bad.max_iterations = 0;
  EXPECT_FALSE(bad.Validate().ok());
}

}  // namespace
}  // namespace hullcast::tracking
