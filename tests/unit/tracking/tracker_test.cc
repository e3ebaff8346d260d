// Coherent segments over a sequence (§3): two capsules, one translating.
#include "tracking/tracker.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <map>
#include <set>

#include "tests/unit/tracking/test_shapes.h"
#include "tracking/point_index.h"

#include <Eigen/Geometry>
#include <cmath>

namespace hullcast::tracking {
namespace {

using testing::Capsule;

TrackerOptions TestOptions() {
  TrackerOptions o;
  o.segmentation.target_vertices = 800;  // small meshes: keep the test quick
  return o;
}

std::vector<Capsule> TwoCapsules() {
  return {{Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0.5, 0, 0), 0.08, 0},
          {Eigen::Vector3d(0, 0.6, 0), Eigen::Vector3d(0.5, 0.6, 0), 0.08, 1}};
}

// The segment id most vertices of `part` have.
int32_t MajorityId(const TriangleMesh& mesh, const std::vector<int32_t>& primary, int32_t part, double* share) {
  std::map<int32_t, size_t> counts;
  size_t n = 0;
  const auto& parts = mesh.int_attributes.at("part");
  for (size_t v = 0; v < primary.size(); ++v) {
    if (parts[v] != part) continue;
    ++n;
    ++counts[primary[v]];
  }
  int32_t best = kNoTrackedSegment;
  size_t best_n = 0;
  for (auto [id, c] : counts) {
    if (c > best_n) best = id, best_n = c;
  }
  if (share) *share = n ? static_cast<double>(best_n) / static_cast<double>(n) : 0.0;
  return best;
}

const TrackedSegment* Find(const TrackerFrame& f, int32_t id) {
  for (const auto& s : f.segments) {
    if (static_cast<int32_t>(s.id) == id) return &s;
  }
  return nullptr;
}

TEST(Tracker, KeepsIdsStableAndReportsTheMotionOfRigidParts) {
  const TriangleMesh base = testing::MeshCapsuleUnion(TwoCapsules(), 0.03);
  auto tracker = Tracker::Create(TestOptions());
  ASSERT_TRUE(tracker.ok()) << tracker.status().ToString();

  TrackerFrame first = tracker->Track(base, FrameId(100));
  EXPECT_TRUE(first.summary.resegmented);
  EXPECT_FALSE(first.summary.degenerate);
  ASSERT_GE(first.segments.size(), 2u) << first.summary.ToString();
  EXPECT_GT(tracker->epsilon(), 0.0);
  double share0 = 0, share1 = 0;
  const int32_t id0 = MajorityId(base, first.primary, 0, &share0);
  const int32_t id1 = MajorityId(base, first.primary, 1, &share1);
  ASSERT_NE(id0, kNoTrackedSegment);
  ASSERT_NE(id1, kNoTrackedSegment);
  EXPECT_NE(id0, id1);
  EXPECT_GT(share0, 0.5);
  EXPECT_GT(share1, 0.5);
  std::set<uint32_t> ids;
  for (const auto& s : first.segments) {
    ids.insert(s.id);
    EXPECT_EQ(s.seed_frame_id, FrameId(100));
    EXPECT_TRUE(s.born_this_frame);
  }

  // Capsule 1 moves 2 cm per frame across its axis (unambiguous for ICP),
  // and turns slightly; capsule 0 stays.
  const Eigen::Vector3d step(0.0, 0.0, 0.02);
  for (int k = 1; k <= 6; ++k) {
    TriangleMesh mesh = base;
    Rigid3d motion;
    motion.rotation = Eigen::AngleAxisd(0.02 * k, Eigen::Vector3d::UnitY()).toRotationMatrix();
    motion.translation = step * k;
    const auto& parts = mesh.int_attributes.at("part");
    for (size_t v = 0; v < mesh.num_vertices(); ++v) {
      if (parts[v] == 1) mesh.positions[v] = motion * mesh.positions[v];
    }
    TrackerFrame f = tracker->Track(mesh, FrameId(100 + k));
    SCOPED_TRACE(f.summary.ToString());
    EXPECT_EQ(f.summary.new_segments, 0u);
    EXPECT_EQ(f.summary.retired_segments, 0u);
    std::set<uint32_t> now;
    for (const auto& s : f.segments) {
      now.insert(s.id);
      EXPECT_GT(s.reliability, 0.9) << "segment " << s.id;
      EXPECT_EQ(s.seed_frame_id, FrameId(100));
    }
    EXPECT_EQ(now, ids);
    double s0 = 0, s1 = 0;
    EXPECT_EQ(MajorityId(mesh, f.primary, 0, &s0), id0);
    EXPECT_EQ(MajorityId(mesh, f.primary, 1, &s1), id1);
    EXPECT_GT(s1, 0.5);
    EXPECT_LT(f.summary.uncovered_vertices, mesh.num_vertices() / 20);
    // The moving segment reports the motion, the still one identity.
    const TrackedSegment* moving = Find(f, id1);
    const TrackedSegment* still = Find(f, id0);
    ASSERT_NE(moving, nullptr);
    ASSERT_NE(still, nullptr);
    EXPECT_LT((moving->frame_from_seed.translation - motion.translation).norm(), 0.005);
    EXPECT_LT(Eigen::AngleAxisd(moving->frame_from_seed.rotation * motion.rotation.transpose()).angle(), 0.01);
    EXPECT_LT(still->frame_from_seed.translation.norm(), 0.005);
    size_t total = 0;
    for (const auto& s : f.segments) total += s.vertex_count;
    EXPECT_EQ(total + f.summary.uncovered_vertices, mesh.num_vertices());
  }
}

TEST(Tracker, AddsSegmentsWithNewIdsForANewActor) {
  auto tracker = Tracker::Create(TestOptions());
  ASSERT_TRUE(tracker.ok());
  const std::vector<Capsule> one = {TwoCapsules()[0]};
  TrackerFrame first = tracker->Track(testing::MeshCapsuleUnion(one, 0.03), FrameId(1));
  ASSERT_GE(first.segments.size(), 1u);
  uint32_t max_old = 0;
  for (const auto& s : first.segments) max_old = std::max(max_old, s.id);

  // A second actor walks in: far from every tracked point, so uncovered.
  const TriangleMesh both = testing::MeshCapsuleUnion(TwoCapsules(), 0.03);
  TrackerFrame f = tracker->Track(both, FrameId(2));
  SCOPED_TRACE(f.summary.ToString());
  EXPECT_TRUE(f.summary.resegmented);
  EXPECT_GE(f.summary.new_segments, 1u);
  const int32_t id0 = MajorityId(both, f.primary, 0, nullptr);
  const int32_t id1 = MajorityId(both, f.primary, 1, nullptr);
  EXPECT_LE(id0, static_cast<int32_t>(max_old));  // the first actor keeps its id
  EXPECT_GT(id1, static_cast<int32_t>(max_old));  // the newcomer gets a new one
  const TrackedSegment* fresh = Find(f, id1);
  ASSERT_NE(fresh, nullptr);
  EXPECT_EQ(fresh->seed_frame_id, FrameId(2));
}

TEST(Tracker, RetiresSegmentsThatLeave) {
  TrackerOptions o = TestOptions();
  o.retire_after_frames = 2;
  auto tracker = Tracker::Create(o);
  ASSERT_TRUE(tracker.ok());
  const TriangleMesh both = testing::MeshCapsuleUnion(TwoCapsules(), 0.03);
  TrackerFrame first = tracker->Track(both, FrameId(1));
  const int32_t gone = MajorityId(both, first.primary, 1, nullptr);
  const TriangleMesh one = testing::MeshCapsuleUnion({TwoCapsules()[0]}, 0.03);
  size_t retired = 0;
  TrackerFrame f;
  for (int k = 2; k <= 4; ++k) {
    f = tracker->Track(one, FrameId(k));
    retired += f.summary.retired_segments;
  }
  EXPECT_GE(retired, 1u);
  EXPECT_EQ(Find(f, gone), nullptr);
  EXPECT_NE(MajorityId(one, f.primary, 0, nullptr), kNoTrackedSegment);
}

TEST(Tracker, DegenerateMeshGivesAWarningAndTrackingContinues) {
  auto tracker = Tracker::Create(TestOptions());
  ASSERT_TRUE(tracker.ok());
  const TriangleMesh base = testing::MeshCapsuleUnion(TwoCapsules(), 0.03);
  TrackerFrame first = tracker->Track(base, FrameId(1));
  std::set<uint32_t> ids;
  for (const auto& s : first.segments) ids.insert(s.id);

  TrackerFrame empty = tracker->Track(TriangleMesh{}, FrameId(2));
  EXPECT_TRUE(empty.summary.degenerate);
  ASSERT_FALSE(empty.summary.warnings.empty());
  EXPECT_NE(empty.summary.warnings[0].find("too small"), std::string::npos);
  EXPECT_EQ(empty.segments.size(), ids.size());

  TriangleMesh tiny;
  tiny.AddVertex({0, 0, 0});
  tiny.AddVertex({1, 0, 0});
  tiny.AddVertex({0, 1, 0});
  tiny.AddFace(VertexId(0), VertexId(1), VertexId(2));
  EXPECT_TRUE(tracker->Track(tiny, FrameId(3)).summary.degenerate);

  TriangleMesh bad = base;
  bad.faces.push_back({VertexId(0), VertexId(1), VertexId(999999)});
  TrackerFrame b = tracker->Track(bad, FrameId(4));
  EXPECT_TRUE(b.summary.degenerate);
  EXPECT_FALSE(b.summary.warnings.empty());

  // Non-manifold (a duplicated face: an edge with three faces): a warning, tracked anyway.
  TriangleMesh nm = base;
  nm.faces.push_back(nm.faces[0]);
  TrackerFrame n = tracker->Track(nm, FrameId(5));
  EXPECT_FALSE(n.summary.degenerate);
  EXPECT_FALSE(n.summary.warnings.empty());

  TrackerFrame again = tracker->Track(base, FrameId(6));
  std::set<uint32_t> now;
  for (const auto& s : again.segments) now.insert(s.id);
  EXPECT_EQ(now, ids);
  EXPECT_FALSE(again.summary.degenerate);
}

// A 1.8 m stick figure walking 1 cm per frame: ids stay, no re-segmentation.
// Prints the per-frame times (first frame: segmentation; later: ICP + cover).
TEST(Tracker, StickFigureTranslatingKeepsItsSegments) {
  const TriangleMesh base = testing::MeshCapsuleUnion(testing::StickFigure(), 0.025);
  auto tracker = Tracker::Create(TrackerOptions{});
  ASSERT_TRUE(tracker.ok());
  TrackerFrame first = tracker->Track(base, FrameId(0));
  std::printf("stick figure: %zu vertices; frame 0: %s\n", base.num_vertices(), first.summary.ToString().c_str());
  ASSERT_GE(first.segments.size(), 3u);
  std::set<uint32_t> ids;
  for (const auto& s : first.segments) ids.insert(s.id);
  for (int k = 1; k <= 4; ++k) {
    TriangleMesh mesh = base;
    for (auto& p : mesh.positions) p += Eigen::Vector3d(0.01 * k, 0.0, 0.0);
    TrackerFrame f = tracker->Track(mesh, FrameId(k));
    std::printf("frame %d: %s\n", k, f.summary.ToString().c_str());
    EXPECT_EQ(f.summary.new_segments, 0u);
    // Limbs meet the torso: vertices there are within ε of both.
    EXPECT_GT(f.overlap_vertices.size(), 0u);
    std::set<uint32_t> now;
    for (const auto& s : f.segments) {
      now.insert(s.id);
      EXPECT_LT((s.frame_from_seed.translation - Eigen::Vector3d(0.01 * k, 0, 0)).norm(), 0.01) << "segment " << s.id;
    }
    EXPECT_EQ(now, ids);
  }
}

// Equation 3.1 frame by frame: every vertex within ε of a live segment's
// points, while one capsule turns and slides and a third one appears; the
// overlaps are the other segments within ε (none here: the capsules are
// apart; see the stick figure for overlapping segments).
TEST(Tracker, EveryVertexOfEveryFrameIsWithinEpsilonOfASegment) {
  TrackerOptions o = TestOptions();
  o.report_points = true;
  o.refresh_frames = 3;  // exercise the refresh from the frame's segmentation too
  auto tracker = Tracker::Create(o);
  ASSERT_TRUE(tracker.ok());
  size_t refreshed = 0;
  for (int k = 0; k < 8; ++k) {
    std::vector<Capsule> parts = TwoCapsules();
    parts[1].a.z() += 0.02 * k;
    parts[1].b = parts[1].a + Eigen::AngleAxisd(0.05 * k, Eigen::Vector3d::UnitZ()) * Eigen::Vector3d(0.5, 0, 0);
    if (k >= 4) parts.push_back({Eigen::Vector3d(0, -0.6, 0), Eigen::Vector3d(0, -0.6, 0.4), 0.08, 2});
    const TriangleMesh mesh = testing::MeshCapsuleUnion(parts, 0.03);
    const TrackerFrame f = tracker->Track(mesh, FrameId(k));
    SCOPED_TRACE(f.summary.ToString());
    refreshed += f.summary.refreshed_segments;
    std::vector<Eigen::Vector3d> pts;
    std::set<uint32_t> ids;
    for (const auto& s : f.segments) {
      ids.insert(s.id);
      ASSERT_EQ(s.point_positions.size(), s.points);
      ASSERT_EQ(s.point_ids.size(), s.points);
      pts.insert(pts.end(), s.point_positions.begin(), s.point_positions.end());
    }
    const PointIndex index(pts);
    const double eps = tracker->epsilon();
    for (size_t v = 0; v < mesh.num_vertices(); ++v) {
      double d_sq = 0.0;
      index.Nearest(mesh.positions[v], &d_sq);
      ASSERT_LE(std::sqrt(d_sq), eps) << "frame " << k << " vertex " << v;
      ASSERT_NE(f.primary[v], kNoTrackedSegment);
      ASSERT_TRUE(ids.count(static_cast<uint32_t>(f.primary[v])));
    }
    EXPECT_EQ(f.summary.uncovered_vertices, 0u);
    ASSERT_EQ(f.overlap_vertices.size(), f.overlap_segments.size());
    ASSERT_EQ(f.overlap_vertices.size(), f.overlap_weights.size());
    for (size_t i = 0; i < f.overlap_vertices.size(); ++i) {
      EXPECT_NE(f.primary[f.overlap_vertices[i]], static_cast<int32_t>(f.overlap_segments[i]));
      EXPECT_TRUE(ids.count(f.overlap_segments[i]));
      EXPECT_GE(f.overlap_weights[i], 0.0f);
      EXPECT_LE(f.overlap_weights[i], 1.0f);
    }
    if (k == 4) {
      // The newcomer: far from every segment, so it was segmented and added.
      EXPECT_TRUE(f.summary.resegmented);
      EXPECT_GE(f.summary.new_segments, 1u);
      EXPECT_NE(MajorityId(mesh, f.primary, 2, nullptr), MajorityId(mesh, f.primary, 0, nullptr));
    }
  }
  EXPECT_GT(refreshed, 0u);
  // The history over the window, oldest first, ends at the last frame.
  const auto h = tracker->History(0);
  ASSERT_FALSE(h.empty());
  EXPECT_EQ(h.back().first, FrameId(7));
}

TEST(Tracker, OptionsValidate) {
  EXPECT_TRUE(TrackerOptions{}.Validate().ok());
  TrackerOptions o;
  o.epsilon = -1;
  EXPECT_FALSE(o.Validate().ok());
  o = {};
  o.repeat_overlap = 1.5;
  EXPECT_FALSE(o.Validate().ok());
  o = {};
  o.window_frames = 33;
  EXPECT_FALSE(o.Validate().ok());
  o = {};
  o.icp_points_per_segment = 2;
  EXPECT_FALSE(o.Validate().ok());
  o = {};
  o.refresh_frames = -1;
  EXPECT_FALSE(o.Validate().ok());
  o = {};
  o.retire_after_frames = 0;
  EXPECT_FALSE(o.Validate().ok());
  EXPECT_FALSE(Tracker::Create(o).ok());
}

}  // namespace
}  // namespace hullcast::tracking
