#include "tracking/segment_icp.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "tests/unit/tracking/test_shapes.h"
#include "tracking/frame_features.h"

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

// Pair rejection by shape diameter and eccentricity (§3.3.1): with source
// features that contradict the target's everywhere, every pair is rejected and
// the registration fails; with agreeing features it succeeds as before.
TEST(SegmentIcp, RejectsPairsWithDiscrepantFeatures) {
  TriangleMesh limb = testing::MeshCapsuleUnion(testing::LShape(), 0.03);
  limb.ComputeVertexNormals();
  const auto frame = FrameGeometry::Build(limb, FrameFeatureOptions{});
  const Cloud source = Transformed(limb, Rigid3d{});
  std::vector<float> diameter(source.points.size()), eccentricity(source.points.size());
  for (size_t i = 0; i < diameter.size(); ++i) {
    diameter[i] = frame->Diameter(static_cast<uint32_t>(i));
    eccentricity[i] = frame->Eccentricity(static_cast<uint32_t>(i));
  }
  size_t known = 0;
  for (const float d : diameter) known += d > 0.0f ? 1 : 0;
  EXPECT_GT(known, diameter.size() * 9 / 10);  // a closed mesh: the inward rays hit
  Rigid3d small;
  small.translation = Eigen::Vector3d(0.01, 0.0, 0.0);
  IcpFeatures agree{&diameter, &eccentricity, frame.get()};
  auto ok = AlignSegment(source.points, source.normals, frame->positions(), frame->normals(), frame->index(), small,
                         IcpOptions{}, &agree);
  ASSERT_TRUE(ok.ok()) << ok.status().ToString();
  EXPECT_LT(ok->target_from_source.translation.norm(), 1e-3);

  std::vector<float> thick(diameter.size());
  for (size_t i = 0; i < thick.size(); ++i) thick[i] = 5.0f * diameter[i];  // five times thicker than anything here
  IcpFeatures contradict{&thick, nullptr, frame.get()};
  auto bad = AlignSegment(source.points, source.normals, frame->positions(), frame->normals(), frame->index(), small,
                          IcpOptions{}, &contradict);
  EXPECT_FALSE(bad.ok());
  std::vector<float> far_ecc(eccentricity.size());
  for (size_t i = 0; i < far_ecc.size(); ++i) far_ecc[i] = eccentricity[i] > 0.5f ? 0.0f : 1.0f;
  IcpFeatures contradict_ecc{nullptr, &far_ecc, frame.get()};
  EXPECT_FALSE(AlignSegment(source.points, source.normals, frame->positions(), frame->normals(), frame->index(), small,
                            IcpOptions{}, &contradict_ecc)
                   .ok());
}

TEST(SegmentIcp, OrthonormalizedRepairsADriftedRotation) {
  Rigid3d t;
  t.rotation = Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitY()).toRotationMatrix();
  t.rotation(0, 1) += 0.05;  // no longer a rotation
  const Rigid3d r = Orthonormalized(t);
  EXPECT_LT((r.rotation.transpose() * r.rotation - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  EXPECT_NEAR(r.rotation.determinant(), 1.0, 1e-12);
  EXPECT_LT((r.rotation - t.rotation).norm(), 0.06);
}

TEST(SegmentIcp, RejectsBadInput) {
  const std::vector<Eigen::Vector3d> pts = {{0, 0, 0}, {1, 0, 0}};
  const PointIndex index(pts);
  EXPECT_FALSE(AlignSegment(pts, {}, pts, pts, index, Rigid3d{}, IcpOptions{}).ok());
  EXPECT_FALSE(AlignSegment(pts, pts, pts, pts, index, Rigid3d{}, IcpOptions{}).ok());  // too few pairs
  IcpOptions bad;
  bad.max_iterations = 0;
  EXPECT_FALSE(bad.Validate().ok());
  bad = {};
  bad.max_diameter_ratio = 0.5;
  EXPECT_FALSE(bad.Validate().ok());
}

}  // namespace
}  // namespace hullcast::tracking
