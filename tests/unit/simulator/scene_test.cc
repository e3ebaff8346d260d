// The motions: each exists and renders; contacts the issue asks for happen
// (hands on the torso, feet together, hands shaking, props held and thrown);
// vertex order is stable; the actor of enter_exit leaves the view.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "core/mesh.h"
#include "simulator/body.h"
#include "simulator/studio.h"

namespace hullcast::sim {
namespace {

std::unique_ptr<Studio> Make(const std::string& motion, int cameras = 8) {
  SimOptions o;
  o.motion = motion;
  o.num_cameras = cameras;
  auto s = Studio::Create(o);
  EXPECT_TRUE(s.ok()) << s.status().ToString();
  return std::move(s).value();
}

std::vector<Eigen::Vector3d> PartVertices(const TriangleMesh& m, std::initializer_list<int> parts) {
  std::vector<Eigen::Vector3d> out;
  const auto& label = m.int_attributes.at("part");
  for (size_t v = 0; v < m.num_vertices(); ++v)
    for (int p : parts)
      if (label[v] == p) out.push_back(m.positions[v]);
  return out;
}

double MinDistance(const std::vector<Eigen::Vector3d>& a, const std::vector<Eigen::Vector3d>& b) {
  double best = 1e9;
  for (const auto& p : a)
    for (const auto& q : b) best = std::min(best, (p - q).squaredNorm());
  return std::sqrt(best);
}

// Smallest distance over frames [0, frames) between two part sets.
double ClosestOverFrames(const Studio& s, int frames, std::initializer_list<int> a, std::initializer_list<int> b,
                         int step = 1) {
  double best = 1e9;
  for (int i = 0; i < frames; i += step) {
    auto f = s.Render(i, false, true);
    best = std::min(best, MinDistance(PartVertices(f->truth, a), PartVertices(f->truth, b)));
  }
  return best;
}

TEST(SceneTest, EveryMotionExistsAndRenders) {
  ASSERT_EQ(MotionNames().size(), 6u);
  for (const std::string& m : MotionNames()) {
    auto s = Make(m, 4);
    auto f = s->Render(30);
    ASSERT_TRUE(f.ok()) << m;
    ASSERT_EQ(f->views.size(), 4u);
    EXPECT_EQ(f->truth.num_vertices(), s->RestMesh().num_vertices());
    EXPECT_EQ(f->truth.int_attributes.at("part").size(), f->truth.num_vertices());
    EXPECT_TRUE(AnalyzeTopology(f->truth).closed) << m;
    int seen = 0;
    for (const auto& v : f->views) seen += cv::countNonZero(v.mask) > 0;
    EXPECT_GE(seen, m == "enter_exit" ? 1 : 4) << m;
    EXPECT_EQ(f->parts.size(), static_cast<size_t>(kNumBones * (m == "handshake" ? 2 : 1) + (m == "juggle" ? 2 : 0)));
  }
  SimOptions bad;
  bad.motion = "moonwalk";
  EXPECT_FALSE(Studio::Create(bad).ok());
}

TEST(SceneTest, ConnectivityAndVertexOrderAreStable) {
  auto s = Make("walk", 1);
  auto a = s->Render(0, false), b = s->Render(40, false);
  ASSERT_EQ(a->truth.num_vertices(), b->truth.num_vertices());
  EXPECT_EQ(a->truth.faces, b->truth.faces);
  EXPECT_EQ(a->truth.int_attributes, b->truth.int_attributes);
  // Vertex ids are trajectories: head vertices stay near the head, far from the feet.
  const auto& part = a->truth.int_attributes.at("part");
  for (size_t v = 0; v < part.size(); v += 31) {
    if (part[v] != kHead) continue;
    EXPECT_GT(b->truth.positions[v].z(), 1.4);
  }
  // The actor really walks.
  double moved = 0;
  for (size_t v = 0; v < a->truth.num_vertices(); ++v) moved += (a->truth.positions[v] - b->truth.positions[v]).norm();
  EXPECT_GT(moved / a->truth.num_vertices(), 0.5);
}

TEST(SceneTest, PartTransformsMoveTheirVertices) {
  auto s = Make("dance", 1);
  auto f = s->Render(21, false);
  const TriangleMesh& rest = s->RestMesh();
  const auto& part = rest.int_attributes.at("part");
  // A vertex far from any joint moves with its part's transform.
  int checked = 0;
  for (const PartTransform& p : f->parts) {
    if (p.part != kHead && p.part != kLShin) continue;
    for (size_t v = 0; v < rest.num_vertices(); v += 7) {
      if (part[v] != p.part) continue;
      const double err = (p.world_from_part * rest.positions[v] - f->truth.positions[v]).norm();
      if (p.part == kHead && rest.positions[v].z() > 1.65) {
        EXPECT_LT(err, 1e-6);
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 10);
}

TEST(SceneTest, DanceArmsTouchTorsoAndFeetTouch) {
  auto s = Make("dance", 1);
  // Over one 2 s cycle (50 frames) the hands reach the torso and the feet meet.
  EXPECT_LT(ClosestOverFrames(*s, 50, {kLHand, kRHand, kLForearm, kRForearm}, {kSpine, kChest, kPelvis}, 2), 0.01);
  EXPECT_LT(ClosestOverFrames(*s, 50, {kLFoot, kLShin}, {kRFoot, kRShin}, 2), 0.01);
  // ... and separate again.
  auto open = s->Render(0, false);
  EXPECT_GT(MinDistance(PartVertices(open->truth, {kLHand}), PartVertices(open->truth, {kSpine, kChest, kPelvis})),
            0.1);
}

TEST(SceneTest, HandshakeHandsMeet) {
  auto s = Make("handshake", 1);
  auto f = s->Render(50, false);  // 2 s: mid-shake
  EXPECT_LT(MinDistance(PartVertices(f->truth, {kRHand}), PartVertices(f->truth, {kPartsPerActor + kRHand})), 0.01);
  auto apart = s->Render(0, false);
  EXPECT_GT(MinDistance(PartVertices(apart->truth, {kRHand}), PartVertices(apart->truth, {kPartsPerActor + kRHand})),
            0.2);
}

TEST(SceneTest, JugglingPropsAreHeldAndFlyBallistically) {
  auto s = Make("juggle", 1);
  const double dt = 1.0 / 25;
  // Held (t = 0.1 s, club in the right hand): touching the hand.
  auto held = s->Render(2, false);
  EXPECT_LT(MinDistance(PartVertices(held->truth, {kFirstPropPart}), PartVertices(held->truth, {kRHand})), 0.005);
  EXPECT_LT(MinDistance(PartVertices(held->truth, {kFirstPropPart + 1}), PartVertices(held->truth, {kLHand})), 0.005);
  // In flight (t = 0.6 s): the club's centre accelerates at g and is away from both hands.
  auto centre = [&](int64_t frame) {
    auto f = s->Render(frame, false);
    for (const auto& p : f->parts)
      if (p.part == kFirstPropPart) return Eigen::Vector3d(p.world_from_part.translation);
    return Eigen::Vector3d(Eigen::Vector3d::Zero());
  };
  const Eigen::Vector3d a = (centre(16) - 2 * centre(15) + centre(14)) / (dt * dt);
  EXPECT_NEAR(a.z(), -9.81, 0.05);
  EXPECT_NEAR(a.x(), 0.0, 0.05);
  auto flying = s->Render(15, false);
  EXPECT_GT(MinDistance(PartVertices(flying->truth, {kFirstPropPart}), PartVertices(flying->truth, {kLHand, kRHand})),
            0.1);
}

TEST(SceneTest, EnterExitLeavesTheFieldOfView) {
  auto s = Make("enter_exit", 8);
  // At the start the actor is outside the ring: some cameras do not see it at all,
  // none sees it whole; in the middle of the walk every camera sees it.
  auto start = s->Render(0);
  int empty = 0;
  for (const auto& v : start->views) empty += cv::countNonZero(v.mask) == 0;
  EXPECT_GE(empty, 1);
  bool all_seen = false;
  for (int64_t i = 100; i < 160 && !all_seen; i += 10) {
    auto f = s->Render(i);
    int seen = 0;
    for (const auto& v : f->views) seen += cv::countNonZero(v.mask) > 0;
    all_seen = seen == 8;
  }
  EXPECT_TRUE(all_seen);
}

TEST(SceneTest, SpinIsFast) {
  auto s = Make("spin", 1);
  auto a = s->Render(10, false), b = s->Render(11, false);
  const Eigen::Matrix3d r = a->parts[kPelvis].world_from_part.rotation.transpose() * b->parts[kPelvis].world_from_part.rotation;
  EXPECT_GT(Eigen::AngleAxisd(r).angle(), 15 * M_PI / 180);  // > 15° per frame at 25 Hz
}

}  // namespace
}  // namespace hullcast::sim
