// The humanoid and its props: closed manifold meshes, skeleton, skinning, clothing.
#include <gtest/gtest.h>

#include <set>

#include "core/mesh.h"
#include "simulator/body.h"
#include "simulator/scene.h"
#include "simulator/surface.h"

namespace hullcast::sim {
namespace {

TEST(ActorTest, BodyIsOneClosedOrientedManifold) {
  const BodyModel body = BuildBody(1.75, 0.03, Outfit{});
  const TopologyReport t = AnalyzeTopology(body.rest);
  EXPECT_TRUE(t.closed) << t.ToString();
  EXPECT_TRUE(t.manifold) << t.ToString();
  EXPECT_TRUE(t.oriented) << t.ToString();
  EXPECT_EQ(t.components, 1u) << t.ToString();
  EXPECT_EQ(t.degenerate_faces, 0u);
  EXPECT_GT(body.rest.SignedVolume(), 0.04);  // outward faces; a person is ~0.06-0.08 m³
  EXPECT_LT(body.rest.SignedVolume(), 0.12);
  EXPECT_GE(body.rest.num_faces(), 5000u);
  EXPECT_LE(body.rest.num_faces(), 20000u);
}

TEST(ActorTest, SkeletonHasTheNamedBonesAndEveryVertexAPart) {
  EXPECT_GE(kNumBones, 15);
  std::set<std::string> names;
  for (int b = 0; b < kNumBones; ++b) {
    names.insert(BoneName(b));
    if (b > 0) EXPECT_LT(BoneParent(b), b);  // parents first
  }
  for (const char* n : {"head", "chest", "pelvis", "l_upper_arm", "r_forearm", "l_hand", "r_thigh", "l_shin", "r_foot"})
    EXPECT_TRUE(names.count(n)) << n;
  const BodyModel body = BuildBody(1.75, 0.03, Outfit{});
  const auto& part = body.rest.int_attributes.at("part");
  ASSERT_EQ(part.size(), body.rest.num_vertices());
  std::set<int> used(part.begin(), part.end());
  EXPECT_EQ(static_cast<int>(used.size()), kNumBones);  // every bone owns some surface
  for (const SkinWeights& w : body.weights) {
    float sum = 0;
    for (float x : w.weight) sum += x;
    EXPECT_NEAR(sum, 1.0f, 1e-5f);
  }
}

TEST(ActorTest, ChildAndAdultSizes) {
  for (double h : {1.2, 1.75, 1.95}) {
    const BodyModel body = BuildBody(h, 0.04, Outfit{});
    double lo = 1e9, hi = -1e9;
    for (const auto& p : body.rest.positions) {
      lo = std::min(lo, p.z());
      hi = std::max(hi, p.z());
    }
    EXPECT_NEAR(lo, 0.0, 1e-9);
    EXPECT_NEAR(hi, h, 0.03 * h) << h;
    EXPECT_TRUE(AnalyzeTopology(body.rest).closed) << h;
  }
}

TEST(ActorTest, RestPoseSkinsToRestAndRotationsAreRigid) {
  const BodyModel body = BuildBody(1.75, 0.03, Outfit{});
  ActorPose rest;
  std::vector<Eigen::Vector3d> out;
  SkinVertices(body, SkinningTransforms(body.skeleton, rest), &out);
  for (size_t v = 0; v < out.size(); ++v) ASSERT_LT((out[v] - body.rest.positions[v]).norm(), 1e-6);  // float weights
  // Turning the whole actor moves every vertex rigidly.
  ActorPose turned;
  turned.world_from_model.rotation = Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  turned.world_from_model.translation = Eigen::Vector3d(1, 2, 0);
  SkinVertices(body, SkinningTransforms(body.skeleton, turned), &out);
  for (size_t v = 0; v < out.size(); v += 97)
    EXPECT_LT((out[v] - turned.world_from_model * body.rest.positions[v]).norm(), 1e-6);
}

TEST(ActorTest, ClothingColoursAndNoChromaGreen) {
  const BodyModel body = BuildBody(1.75, 0.03, Outfit{});
  std::set<Rgb8> colours(body.rest.colors.begin(), body.rest.colors.end());
  EXPECT_GE(colours.size(), 5u);  // skin, hair, two shirt colours, trousers, shoes
  for (const Rgb8& c : colours) EXPECT_FALSE(c[1] > c[0] + 30 && c[1] > c[2] + 30) << int(c[0]) << "," << int(c[1]);
}

TEST(ActorTest, IsosurfaceOfASphereIsClosedAndRound) {
  const TriangleMesh m = ExtractIsosurface([](const Eigen::Vector3d& p) { return p.norm() - 0.5; },
                                           Eigen::Vector3d::Constant(-0.5), Eigen::Vector3d::Constant(0.5), 0.05, 3);
  const TopologyReport t = AnalyzeTopology(m);
  EXPECT_TRUE(t.closed && t.manifold && t.oriented) << t.ToString();
  EXPECT_EQ(t.euler_characteristic, 2);
  for (const auto& p : m.positions) EXPECT_NEAR(p.norm(), 0.5, 0.01);
  EXPECT_NEAR(m.SignedVolume(), 4.0 / 3.0 * M_PI * 0.125, 0.02);
}

TEST(ActorTest, PropsAreClosed) {
  SimOptions o;
  o.motion = "juggle";
  auto scene = Scene::Create(o);
  ASSERT_TRUE(scene.ok());
  const TopologyReport t = AnalyzeTopology((*scene)->rest());
  EXPECT_TRUE(t.closed && t.manifold && t.oriented) << t.ToString();
  EXPECT_EQ(t.components, 3u);  // actor, club, ball
  const auto& part = (*scene)->rest().int_attributes.at("part");
  EXPECT_EQ(std::count(part.begin(), part.end(), kFirstPropPart) > 100, true);
  EXPECT_EQ(std::count(part.begin(), part.end(), kFirstPropPart + 1) > 100, true);
}

}  // namespace
}  // namespace hullcast::sim
