// Issue 7 acceptance 1 and 2: the online ε-cover (tracking/tracker.h) on the
// simulator's sequences through EPVH hulls (rendered masks → contours → EPVH),
// evaluated against the simulator's part labels (hull vertices take the part
// of the nearest true vertex), beside the per-frame baseline (static
// segmentation of every frame, ids carried by overlap: tracking/frame_matching.h)
// run in the same test on the same hulls.
//
// HULLCAST_EVAL_FRAMES overrides the sequence length (default 200, the issue's).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <set>

#include "tests/integration/tracking_eval/sim_hulls.h"
#include "tracking/convex_segmentation.h"
#include "tracking/frame_matching.h"
#include "tracking/point_index.h"
#include "tracking/segmentation_metrics.h"
#include "tracking/tracker.h"

namespace hullcast::tracking {
namespace {

int SequenceFrames() {
  const char* env = std::getenv("HULLCAST_EVAL_FRAMES");
  const int n = env ? std::atoi(env) : 0;
  return n > 0 ? n : 200;
}

std::unique_ptr<sim::Studio> MakeStudio(const std::string& motion) {
  sim::SimOptions o;
  o.motion = motion;
  auto studio = sim::Studio::Create(o);
  EXPECT_TRUE(studio.ok()) << studio.status().ToString();
  return studio.ok() ? std::move(*studio) : nullptr;
}

// Segments as vertex sets (by primary id) for the purity measure.
std::vector<Segment> SegmentsOf(const std::vector<int32_t>& ids) {
  std::map<int32_t, Segment> by_id;
  for (size_t v = 0; v < ids.size(); ++v) {
    if (ids[v] >= 0) by_id[ids[v]].vertices.push_back(VertexId(static_cast<uint32_t>(v)));
  }
  std::vector<Segment> out;
  for (auto& [id, s] : by_id) out.push_back(std::move(s));
  return out;
}

struct Scores {
  double rand = 0.0, purity = 0.0, coherence = 0.0, coherence_vertices = 0.0;
  size_t frames = 0, ids = 0;
  double ms = 0.0;  // mean per frame
};

struct Accumulator {
  double rand_sum = 0.0, purity_sum = 0.0, ms_sum = 0.0;
  size_t frames = 0;
  CoherenceAccumulator coherence;
  void Add(const std::vector<int32_t>& ids, const std::vector<int32_t>& truth, double ms) {
    rand_sum += RandIndex(ids, truth);
    purity_sum += SegmentPurity(SegmentsOf(ids), truth).weighted;
    ms_sum += ms;
    coherence.AddFrame(ids, truth);
    ++frames;
  }
  Scores Get() const {
    Scores s;
    s.frames = frames;
    if (frames == 0) return s;
    s.rand = rand_sum / static_cast<double>(frames);
    s.purity = purity_sum / static_cast<double>(frames);
    s.ms = ms_sum / static_cast<double>(frames);
    s.coherence = coherence.coherence();
    s.coherence_vertices = coherence.vertex_weighted();
    s.ids = coherence.segments();
    return s;
  }
};

// Largest distance from a vertex of the frame to the nearest point of any live
// segment (equation 3.1 asks for < ε everywhere), from the reported points.
double WorstCoverDistance(const TriangleMesh& mesh, const TrackerFrame& f) {
  std::vector<Eigen::Vector3d> pts;
  for (const auto& s : f.segments) pts.insert(pts.end(), s.point_positions.begin(), s.point_positions.end());
  if (pts.empty()) return std::numeric_limits<double>::infinity();
  const PointIndex index(pts);
  double worst = 0.0;
  for (const auto& p : mesh.positions) {
    double d_sq = 0.0;
    index.Nearest(p, &d_sq);
    worst = std::max(worst, std::sqrt(d_sq));
  }
  return worst;
}

TrackerOptions EvalOptions() {
  TrackerOptions o;
  o.report_points = true;  // the test checks the cover from the segments' points
  return o;
}

// What the test holds, per sequence: the ε-cover on every vertex of every
// frame, and issue 7's targets: Rand index >= 0.85, temporal coherence >=
// 0.9, both above the per-frame baseline's (all asserted). Measured over 200
// frames on the hulls of main as of 84006a9 (contours 0.3 px outwards), the
// refresh overlaying each 5th frame's static cut (and each frame with a
// large uncovered region) on the live segments (tracker.h), for two vertex
// orders of the same hulls (EPVH's parallel output order varies from run to
// run; the second order is a seeded shuffle):
//   dance     coherence 0.936 / 0.952 (baseline 0.845 / 0.832),
//             Rand 0.9342 / 0.9354 (baseline 0.9310 / 0.9310), ids 442 / 451 (736 / 710);
//   handshake coherence 0.961 (baseline 0.871), Rand 0.9681 (baseline 0.9665), ids 785 (1092).
// The Rand margin is small (+0.003 to +0.004 on the dance, +0.0016 on the
// handshake, where the pairs across the two actors are easy for both); the
// coherence margin is wide. Where the online labels still lose: segments
// that straddle two bones of a straight limb (the static cut cannot split
// it) flip the bone they map to, and in the dance's contacts (legs crossed
// until the feet touch, arms laid on the belly) a segment can slide onto the
// touching part (the thesis' own failure case, §3.5 and figure 3.9-b) until
// the next refresh retires it.
void EvaluateSequence(const std::string& motion) {
  auto studio = MakeStudio(motion);
  ASSERT_NE(studio, nullptr);
  const int frames = SequenceFrames();
  auto tracker = Tracker::Create(EvalOptions());
  ASSERT_TRUE(tracker.ok()) << tracker.status().ToString();
  OverlapIdMatcher matcher;
  Accumulator online, baseline;
  size_t resegmented = 0, patches = 0, adopted = 0, retired = 0, degenerate = 0;
  double ms_epvh = 0.0, worst_cover = 0.0;
  std::vector<double> online_ms;
  for (int i = 0; i < frames; ++i) {
    auto hull = eval::MakeSimHull(*studio, i);
    ASSERT_TRUE(hull.ok()) << hull.status().ToString();
    ms_epvh += hull->ms_epvh;
    ASSERT_GT(hull->hull.num_vertices(), 100u) << "frame " << i;

    Stopwatch w;
    const TrackerFrame f = tracker->Track(hull->hull, FrameId(static_cast<uint64_t>(i)));
    const double ms = w.ElapsedMs();
    online_ms.push_back(ms);
    if (f.summary.degenerate) {
      ++degenerate;
      continue;
    }
    resegmented += f.summary.resegmented ? 1 : 0;
    patches += f.summary.patch_segments;
    adopted += f.summary.adopted_vertices;
    retired += f.summary.retired_segments;
    // Equation 3.1 on every vertex of every frame, checked from the points.
    const double eps = tracker->epsilon();
    const double worst = WorstCoverDistance(hull->hull, f);
    worst_cover = std::max(worst_cover, worst / eps);
    ASSERT_LE(worst, eps) << motion << " frame " << i << ": a vertex is " << worst << " m from every segment (ε "
                          << eps << "); " << f.summary.ToString();
    for (const int32_t p : f.primary) ASSERT_NE(p, kNoTrackedSegment) << motion << " frame " << i;
    online.Add(f.primary, hull->labels, ms);

    Stopwatch wb;
    SegmentationOptions so;
    so.epsilon = eps;  // the same ε as the tracker's segmentations
    auto r = SegmentConvex(hull->hull, so);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    const std::vector<int32_t> ids = matcher.Match(hull->hull.positions, r->primary);
    baseline.Add(ids, hull->labels, wb.ElapsedMs());
  }
  const Scores a = online.Get(), b = baseline.Get();
  std::sort(online_ms.begin(), online_ms.end());
  std::printf(
      "%s, %d frames through EPVH (mean %.1f ms/hull), ε %.3f m, worst cover distance %.2f ε\n"
      "  online ε-cover : rand %.4f  purity %.3f  coherence %.3f (vertex-weighted %.3f)  ids %zu  "
      "mean %.1f ms/frame (median %.1f)  resegmented %zu frames, patches %zu, adopted %zu vertices, retired %zu, "
      "degenerate %zu\n"
      "  per-frame base : rand %.4f  purity %.3f  coherence %.3f (vertex-weighted %.3f)  ids %zu  mean %.1f ms/frame\n",
      motion.c_str(), frames, ms_epvh / frames, tracker->epsilon(), worst_cover, a.rand, a.purity, a.coherence,
      a.coherence_vertices, a.ids, a.ms, online_ms[online_ms.size() / 2], resegmented, patches, adopted, retired,
      degenerate, b.rand, b.purity, b.coherence, b.coherence_vertices, b.ids, b.ms);
  if (std::getenv("HULLCAST_EVAL_VERBOSE")) std::printf("online ids:\n%s", online.coherence.Report().c_str());
  const bool met = a.coherence >= 0.9 && a.coherence > b.coherence && a.rand > b.rand;
  std::printf("  issue 7 targets (coherence >= 0.9, coherence and rand above the baseline): %s\n",
              met ? "met" : "NOT met");
  EXPECT_EQ(a.frames, static_cast<size_t>(frames));
  EXPECT_GE(a.rand, 0.85) << motion;
  EXPECT_GE(a.coherence, 0.9) << motion;
  EXPECT_GT(a.coherence, b.coherence) << motion;
  EXPECT_GT(a.rand, b.rand) << motion;
  // Ids are more stable than the baseline's matching by overlap (measured:
  // 0.6 and 0.72 times its ids on the dance and the handshake, where the
  // static cut of the two actors reaching out changes from frame to frame).
  EXPECT_LT(a.ids, b.ids) << motion;
}

TEST(TrackingEval, DanceThroughEpvhHulls) { EvaluateSequence("dance"); }

TEST(TrackingEval, HandshakeThroughEpvhHulls) { EvaluateSequence("handshake"); }

// Acceptance 2, first half: the juggler's club, held in the right hand, is
// thrown; within 10 frames of leaving the hand it is a segment of its own.
// The truth says when it leaves: the first frame at which no club vertex is
// within 2 cm of a right-hand vertex.
TEST(TrackingEval, ThrownClubBecomesItsOwnSegment) {
  auto studio = MakeStudio("juggle");
  ASSERT_NE(studio, nullptr);
  constexpr int32_t kClub = sim::kFirstPropPart + 0;
  constexpr int32_t kRightHand = 10;  // actor 0, bone 10 (docs/simulator.md)
  auto gap = [&](const TriangleMesh& truth) {
    const auto& part = truth.int_attributes.at("part");
    std::vector<Eigen::Vector3d> hand;
    for (size_t v = 0; v < truth.num_vertices(); ++v) {
      if (part[v] == kRightHand) hand.push_back(truth.positions[v]);
    }
    const PointIndex index(hand);
    double best = std::numeric_limits<double>::infinity();
    for (size_t v = 0; v < truth.num_vertices(); ++v) {
      if (part[v] != kClub) continue;
      double d_sq = 0.0;
      index.Nearest(truth.positions[v], &d_sq);
      best = std::min(best, std::sqrt(d_sq));
    }
    return best;
  };
  auto tracker = Tracker::Create(EvalOptions());
  ASSERT_TRUE(tracker.ok());
  int release = -1, own_at = -1;
  bool held = false;
  for (int i = 0; i < 60; ++i) {
    auto hull = eval::MakeSimHull(*studio, i);
    ASSERT_TRUE(hull.ok()) << hull.status().ToString();
    const double g = gap(hull->truth);
    if (g < 0.02) held = true;
    if (held && release < 0 && g > 0.02) release = i;
    const TrackerFrame f = tracker->Track(hull->hull, FrameId(static_cast<uint64_t>(i)));
    ASSERT_FALSE(f.summary.degenerate);
    if (release < 0) continue;
    // The club's own segment: most club vertices have it as their primary id
    // and most of its vertices are club vertices.
    std::map<int32_t, size_t> club_ids, all_ids;
    size_t club = 0;
    for (size_t v = 0; v < f.primary.size(); ++v) {
      ++all_ids[f.primary[v]];
      if (hull->labels[v] == kClub) ++club, ++club_ids[f.primary[v]];
    }
    int32_t best = kNoTrackedSegment;
    size_t best_n = 0;
    for (auto [id, n] : club_ids) {
      if (n > best_n) best = id, best_n = n;
    }
    const double recall = club ? static_cast<double>(best_n) / static_cast<double>(club) : 0.0;
    const double purity = best >= 0 ? static_cast<double>(best_n) / static_cast<double>(all_ids[best]) : 0.0;
    std::printf("juggle frame %d (%d after release): club gap %.3f m, %zu club vertices, segment %d recall %.2f "
                "purity %.2f; %s\n",
                i, i - release, g, club, best, recall, purity, f.summary.ToString().c_str());
    if (club > 0 && recall >= 0.7 && purity >= 0.7) {
      own_at = i;
      break;
    }
    if (i >= release + 10) break;
  }
  ASSERT_GE(release, 0) << "the club never left the hand in 60 frames";
  ASSERT_GE(own_at, 0) << "no segment of its own within 10 frames of the release at frame " << release;
  EXPECT_LE(own_at - release, 10);
}

// Acceptance 2, second half: an actor walking into the field of view gets
// segments within 10 frames of being fully visible (every true vertex inside
// every camera's image, from the truth mesh and the cameras).
TEST(TrackingEval, EnteringActorGetsSegments) {
  auto studio = MakeStudio("enter_exit");
  ASSERT_NE(studio, nullptr);
  const auto& cams = studio->cameras();
  auto fully_visible = [&](const TriangleMesh& truth) {
    for (const Camera& c : cams) {
      for (const auto& p : truth.positions) {
        const auto px = c.Project(p);
        if (!px || !c.InImage(*px)) return false;
      }
    }
    return true;
  };
  auto tracker = Tracker::Create(EvalOptions());
  ASSERT_TRUE(tracker.ok());
  int visible_at = -1, segmented_at = -1;
  for (int i = 0; i < 200; ++i) {
    auto hull = eval::MakeSimHull(*studio, i);
    ASSERT_TRUE(hull.ok()) << hull.status().ToString();
    if (visible_at < 0 && fully_visible(hull->truth)) visible_at = i;
    const TrackerFrame f = tracker->Track(hull->hull, FrameId(static_cast<uint64_t>(i)));
    if (visible_at < 0) continue;
    ASSERT_FALSE(f.summary.degenerate) << "frame " << i << ": " << f.summary.ToString();
    std::set<int32_t> ids(f.primary.begin(), f.primary.end());
    const double rand = RandIndex(f.primary, hull->labels);
    const double purity = SegmentPurity(SegmentsOf(f.primary), hull->labels).weighted;
    std::printf("enter_exit frame %d (%d after fully visible): %zu hull vertices, %zu segments, rand %.3f purity "
                "%.3f; %s\n",
                i, i - visible_at, hull->hull.num_vertices(), ids.size(), rand, purity, f.summary.ToString().c_str());
    // Body parts, not one blob: several segments, agreeing with the parts.
    if (!ids.count(kNoTrackedSegment) && ids.size() >= 5 && rand >= 0.8) {
      segmented_at = i;
      break;
    }
    if (i >= visible_at + 10) break;
  }
  ASSERT_GE(visible_at, 0) << "the actor never became fully visible";
  ASSERT_GE(segmented_at, 0) << "no segments within 10 frames of full visibility at frame " << visible_at;
  EXPECT_LE(segmented_at - visible_at, 10);
}

}  // namespace
}  // namespace hullcast::tracking
