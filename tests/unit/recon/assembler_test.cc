// Assembler logic without sockets: grouping, deadlines on an injected clock,
// partial and dropped frames, late and duplicate views, bad input, bounds.
#include "recon/assembler.h"

#include <random>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace hullcast::recon {
namespace {

using ::testing::ElementsAre;

constexpr int64_t kMs = 1'000'000;

std::vector<std::string> Ids(int n) {
  std::vector<std::string> ids;
  for (int i = 0; i < n; ++i) ids.push_back("cam0" + std::to_string(i));
  return ids;
}

v1::SilhouetteFrame View(const std::string& cam, uint64_t frame, int64_t publish_wall_ns = 0) {
  v1::SilhouetteFrame f;
  f.set_schema_version(proto::kSchemaVersion);
  f.set_camera_id(cam);
  f.set_camera_index(static_cast<uint32_t>(cam.back() - '0'));
  f.set_frame_id(frame);
  f.set_width(64);
  f.set_height(48);
  f.set_publish_wall_ns(publish_wall_ns);
  auto* ring = f.add_polygons()->mutable_outer();
  for (float v : {10.f, 10.f, 30.f, 10.f, 30.f, 30.f, 10.f, 30.f}) ring->add_xy(v);
  return f;
}

std::string Bytes(const v1::SilhouetteFrame& f) { return f.SerializeAsString(); }

AssemblerOptions Options(int cameras, size_t min_cameras) {
  AssemblerOptions o;
  o.expected_camera_ids = Ids(cameras);
  o.min_cameras = min_cameras;
  o.deadline_ns = 60 * kMs;
  return o;
}

std::vector<std::string> ViewIds(const v1::ViewSet& s) {
  std::vector<std::string> out;
  for (const auto& v : s.views()) out.push_back(v.camera_id());
  return out;
}

TEST(AssemblerOptions, Validate) {
  EXPECT_TRUE(Options(4, 2).Validate().ok());
  EXPECT_FALSE(Options(4, 5).Validate().ok());
  AssemblerOptions o = Options(3, 2);
  o.expected_camera_ids.push_back("cam00");
  EXPECT_FALSE(o.Validate().ok());
  o = Options(3, 2);
  o.deadline_ns = 0;
  EXPECT_FALSE(o.Validate().ok());
  o = Options(3, 2);
  o.max_frames_in_flight = 0;
  EXPECT_FALSE(o.Validate().ok());
  EXPECT_FALSE(AssemblerOptions{}.Validate().ok());  // no cameras
  EXPECT_EQ(Options(5, 0).RequiredViews(), 5u);
}

TEST(Assembler, CompleteFrameIsEmittedWhenTheLastViewArrives) {
  Assembler a(Options(3, 2), [] { return int64_t{777}; });
  std::vector<v1::ViewSet> out;
  // Arrival order differs from the expected order; the ViewSet follows the latter.
  ASSERT_TRUE(a.AddMessage("cam02", Bytes(View("cam02", 5)), 0, &out).ok());
  ASSERT_TRUE(a.AddMessage("cam00", Bytes(View("cam00", 5)), 1 * kMs, &out).ok());
  EXPECT_TRUE(out.empty());
  EXPECT_EQ(a.summary().in_flight, 1u);
  ASSERT_TRUE(a.AddMessage("cam01", Bytes(View("cam01", 5)), 2 * kMs, &out).ok());
  ASSERT_EQ(out.size(), 1u);
  const v1::ViewSet& s = out[0];
  EXPECT_EQ(s.frame_id(), 5u);
  EXPECT_FALSE(s.partial());
  EXPECT_EQ(s.missing_camera_ids_size(), 0);
  EXPECT_THAT(ViewIds(s), ElementsAre("cam00", "cam01", "cam02"));
  EXPECT_THAT(std::vector<std::string>(s.expected_camera_ids().begin(), s.expected_camera_ids().end()),
              ElementsAre("cam00", "cam01", "cam02"));
  EXPECT_EQ(s.assembled_wall_ns(), 777);
  EXPECT_TRUE(proto::Validate(s).ok());
  EXPECT_EQ(a.summary().complete, 1u);
  EXPECT_EQ(a.summary().in_flight, 0u);
  EXPECT_NEAR(a.summary().assembly_ms_mean, 2.0, 1e-9);
}

TEST(Assembler, InterleavedFramesAreGroupedByFrameId) {
  Assembler a(Options(2, 2));
  std::vector<v1::ViewSet> out;
  ASSERT_TRUE(a.AddView(View("cam00", 1), 0, &out).ok());
  ASSERT_TRUE(a.AddView(View("cam00", 2), 1, &out).ok());
  ASSERT_TRUE(a.AddView(View("cam01", 1), 2, &out).ok());
  ASSERT_EQ(out.size(), 1u);
  ASSERT_TRUE(a.AddView(View("cam01", 2), 3, &out).ok());
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0].frame_id(), 1u);
  EXPECT_EQ(out[1].frame_id(), 2u);
  EXPECT_EQ(a.summary().complete, 2u);
}

// A source that reorders one camera's views (camera_streams_in_order off):
// frames are still grouped by id, and a complete frame closes the open frames
// below it first (frames leave in id order), so the reordered view is late.
TEST(Assembler, ReorderedStreamFramesLeaveInIdOrder) {
  AssemblerOptions o = Options(2, 1);
  o.camera_streams_in_order = false;
  Assembler a(o);
  std::vector<v1::ViewSet> out;
  ASSERT_TRUE(a.AddView(View("cam00", 1), 0, &out).ok());
  ASSERT_TRUE(a.AddView(View("cam00", 2), 1, &out).ok());
  ASSERT_TRUE(a.AddView(View("cam01", 2), 2, &out).ok());
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0].frame_id(), 1u);
  EXPECT_TRUE(out[0].partial());
  EXPECT_EQ(out[1].frame_id(), 2u);
  EXPECT_FALSE(out[1].partial());
  EXPECT_EQ(a.summary().closed_in_order, 1u);
  ASSERT_TRUE(a.AddView(View("cam01", 1), 3, &out).ok());
  EXPECT_EQ(a.summary().late, 1u);
  EXPECT_EQ(out.size(), 2u);
}

TEST(Assembler, DeadlineEmitsPartialFrameWithMissingIds) {
  Assembler a(Options(4, 3));
  std::vector<v1::ViewSet> out;
  ASSERT_TRUE(a.AddView(View("cam00", 9), 100 * kMs, &out).ok());
  ASSERT_TRUE(a.AddView(View("cam01", 9), 110 * kMs, &out).ok());
  ASSERT_TRUE(a.AddView(View("cam03", 9), 120 * kMs, &out).ok());
  ASSERT_EQ(a.NextDeadline(), std::optional<int64_t>(160 * kMs));  // from the first view
  a.Poll(159 * kMs, &out);
  EXPECT_TRUE(out.empty());
  a.Poll(160 * kMs, &out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_TRUE(out[0].partial());
  EXPECT_THAT(ViewIds(out[0]), ElementsAre("cam00", "cam01", "cam03"));
  ASSERT_EQ(out[0].missing_camera_ids_size(), 1);
  EXPECT_EQ(out[0].missing_camera_ids(0), "cam02");
  EXPECT_TRUE(proto::Validate(out[0]).ok());
  EXPECT_EQ(a.summary().partial, 1u);
  EXPECT_EQ(a.summary().missing_views, 1u);
  EXPECT_FALSE(a.NextDeadline().has_value());
  // The missing camera's view is late now.
  out.clear();
  ASSERT_TRUE(a.AddView(View("cam02", 9), 170 * kMs, &out).ok());
  EXPECT_TRUE(out.empty());
  EXPECT_EQ(a.summary().late, 1u);
  EXPECT_EQ(a.summary().in_flight, 0u);
}

TEST(Assembler, DeadlineDropsFrameBelowMinimum) {
  Assembler a(Options(4, 3));
  std::vector<v1::ViewSet> out;
  ASSERT_TRUE(a.AddView(View("cam00", 3), 0, &out).ok());
  ASSERT_TRUE(a.AddView(View("cam01", 3), 0, &out).ok());
  a.Poll(60 * kMs, &out);
  EXPECT_TRUE(out.empty());
  EXPECT_EQ(a.summary().dropped, 1u);
  ASSERT_TRUE(a.AddView(View("cam02", 3), 61 * kMs, &out).ok());
  EXPECT_EQ(a.summary().late, 1u);
  EXPECT_TRUE(out.empty());
}

TEST(Assembler, ExpiredFrameIsClosedBeforeALateViewIsConsidered) {
  // A view that arrives after the deadline (no Poll in between) finds the
  // frame closed: the expiry happens first, then the view is late.
  Assembler a(Options(3, 2));
  std::vector<v1::ViewSet> out;
  ASSERT_TRUE(a.AddView(View("cam00", 1), 0, &out).ok());
  ASSERT_TRUE(a.AddView(View("cam01", 1), 0, &out).ok());
  ASSERT_TRUE(a.AddView(View("cam02", 1), 61 * kMs, &out).ok());
  ASSERT_EQ(out.size(), 1u);
  EXPECT_TRUE(out[0].partial());
  EXPECT_EQ(a.summary().late, 1u);
}

TEST(Assembler, MinCamerasZeroMeansAll) {
  Assembler a(Options(3, 0));
  std::vector<v1::ViewSet> out;
  ASSERT_TRUE(a.AddView(View("cam00", 1), 0, &out).ok());
  ASSERT_TRUE(a.AddView(View("cam01", 1), 0, &out).ok());
  a.Poll(100 * kMs, &out);
  EXPECT_TRUE(out.empty());
  EXPECT_EQ(a.summary().dropped, 1u);
}

TEST(Assembler, DuplicateViewIsCountedAndFirstKept) {
  Assembler a(Options(2, 2));
  std::vector<v1::ViewSet> out;
  ASSERT_TRUE(a.AddView(View("cam00", 4, 111), 0, &out).ok());
  ASSERT_TRUE(a.AddView(View("cam00", 4, 222), 1, &out).ok());
  EXPECT_EQ(a.summary().duplicates, 1u);
  ASSERT_TRUE(a.AddView(View("cam01", 4), 2, &out).ok());
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].views(0).publish_wall_ns(), 111);
  // A complete frame seen again is late, not a duplicate.
  ASSERT_TRUE(a.AddView(View("cam01", 4), 3, &out).ok());
  EXPECT_EQ(a.summary().late, 1u);
  EXPECT_EQ(a.summary().duplicates, 1u);
}

TEST(Assembler, BadMessagesAreCountedByCause) {
  Assembler a(Options(2, 2));
  std::vector<v1::ViewSet> out;
  EXPECT_FALSE(a.AddMessage("cam00", std::string("\x0a\xff\xff\xff\xff\x0f garbage", 12), 0, &out).ok());
  EXPECT_EQ(a.summary().corrupt, 1u);

  v1::SilhouetteFrame v2 = View("cam00", 1);
  v2.set_schema_version(2);
  EXPECT_FALSE(a.AddMessage("cam00", Bytes(v2), 0, &out).ok());
  EXPECT_EQ(a.summary().schema_mismatch, 1u);

  EXPECT_FALSE(a.AddMessage("cam09", Bytes(View("cam09", 1)), 0, &out).ok());
  EXPECT_EQ(a.summary().unknown_camera, 1u);

  EXPECT_FALSE(a.AddMessage("cam01", Bytes(View("cam00", 1)), 0, &out).ok());
  EXPECT_EQ(a.summary().topic_mismatch, 1u);

  v1::SilhouetteFrame two_points = View("cam00", 1);
  two_points.mutable_polygons(0)->mutable_outer()->mutable_xy()->Truncate(4);
  EXPECT_FALSE(a.AddMessage("cam00", Bytes(two_points), 0, &out).ok());
  EXPECT_EQ(a.summary().invalid, 1u);

  EXPECT_EQ(a.summary().bad(), 5u);
  EXPECT_EQ(a.summary().received, 5u);
  EXPECT_EQ(a.summary().views, 0u);
  EXPECT_EQ(a.summary().in_flight, 0u);
  EXPECT_TRUE(out.empty());
  // It still works afterwards.
  ASSERT_TRUE(a.AddMessage("cam00", Bytes(View("cam00", 1)), 0, &out).ok());
  ASSERT_TRUE(a.AddMessage("cam01", Bytes(View("cam01", 1)), 0, &out).ok());
  EXPECT_EQ(out.size(), 1u);
}

TEST(Assembler, RandomBytesNeverCrash) {
  std::mt19937 rng(4);
  Assembler a(Options(3, 2));
  std::vector<v1::ViewSet> out;
  const std::string good = Bytes(View("cam01", 7));
  for (int i = 0; i < 2000; ++i) {
    std::string bytes = good;
    // Flip, truncate or replace: half mutated copies of a valid view, half noise.
    if (i % 2 == 0) {
      for (int k = 0; k < 3; ++k) bytes[rng() % bytes.size()] = static_cast<char>(rng());
      if (rng() % 3 == 0) bytes.resize(rng() % bytes.size());
    } else {
      bytes.resize(rng() % 64);
      for (auto& c : bytes) c = static_cast<char>(rng());
    }
    (void)a.AddMessage(i % 5 == 0 ? "" : "cam01", bytes, i * kMs, &out);
  }
  EXPECT_EQ(a.summary().received, 2000u);
  EXPECT_GT(a.summary().bad(), 0u);
  EXPECT_LE(a.summary().in_flight, a.options().max_frames_in_flight);
}

TEST(Assembler, InFlightIsBoundedByEvictingTheOldest) {
  AssemblerOptions o = Options(3, 1);
  o.max_frames_in_flight = 4;
  Assembler a(o);
  std::vector<v1::ViewSet> out;
  for (uint64_t f = 0; f < 10; ++f) ASSERT_TRUE(a.AddView(View("cam00", f), 0, &out).ok());
  EXPECT_EQ(a.summary().in_flight, 4u);
  EXPECT_EQ(a.summary().evicted, 6u);
  ASSERT_EQ(out.size(), 6u);  // min 1: evicted frames are partial, not dropped
  for (size_t i = 0; i < out.size(); ++i) {
    EXPECT_EQ(out[i].frame_id(), i);
    EXPECT_TRUE(out[i].partial());
  }
  out.clear();
  a.Flush(0, &out);
  EXPECT_EQ(out.size(), 4u);
  EXPECT_EQ(a.summary().in_flight, 0u);
}

TEST(Assembler, HistoryIsBoundedAndOldFramesAreLate) {
  AssemblerOptions o = Options(1, 1);
  o.history = 8;
  Assembler a(o);
  std::vector<v1::ViewSet> out;
  for (uint64_t f = 100; f < 200; ++f) ASSERT_TRUE(a.AddView(View("cam00", f), 0, &out).ok());
  EXPECT_EQ(out.size(), 100u);
  // Forgotten ids (below the remembered ones) are still late.
  ASSERT_TRUE(a.AddView(View("cam00", 101), 0, &out).ok());
  ASSERT_TRUE(a.AddView(View("cam00", 199), 0, &out).ok());
  EXPECT_EQ(a.summary().late, 2u);
  EXPECT_EQ(out.size(), 100u);
}

TEST(Assembler, TriggerRestartIsDetected) {
  AssemblerOptions o = Options(1, 1);
  o.restart_gap = 50;
  Assembler a(o);
  std::vector<v1::ViewSet> out;
  for (uint64_t f = 1000; f < 1005; ++f) ASSERT_TRUE(a.AddView(View("cam00", f), 0, &out).ok());
  ASSERT_TRUE(a.AddView(View("cam00", 0), 0, &out).ok());
  ASSERT_TRUE(a.AddView(View("cam00", 1), 0, &out).ok());
  EXPECT_EQ(a.summary().restarts, 1u);
  EXPECT_EQ(a.summary().late, 0u);
  ASSERT_EQ(out.size(), 7u);
  EXPECT_EQ(out.back().frame_id(), 1u);
}

TEST(Assembler, PartialViewMarksTheSetPartialButCountsAsComplete) {
  Assembler a(Options(2, 2));
  std::vector<v1::ViewSet> out;
  v1::SilhouetteFrame v = View("cam00", 1);
  v.set_partial(true);
  ASSERT_TRUE(a.AddView(v, 0, &out).ok());
  ASSERT_TRUE(a.AddView(View("cam01", 1), 0, &out).ok());
  ASSERT_EQ(out.size(), 1u);
  EXPECT_TRUE(out[0].partial());
  EXPECT_EQ(out[0].missing_camera_ids_size(), 0);
  EXPECT_EQ(a.summary().complete, 1u);
}

}  // namespace
}  // namespace hullcast::recon

namespace hullcast::recon {
namespace {

// A camera whose next view says it dropped frames settles the frames it left
// out at once: no wait for the deadline.
TEST(Assembler, ViewThatDroppedFramesSettlesTheFramesItLeftOut) {
  Assembler a(Options(3, 2));
  std::vector<v1::ViewSet> out;
  ASSERT_TRUE(a.AddView(View("cam02", 4), 0, &out).ok());
  ASSERT_TRUE(a.AddView(View("cam00", 4), 0, &out).ok());
  ASSERT_TRUE(a.AddView(View("cam01", 4), 0, &out).ok());
  ASSERT_EQ(out.size(), 1u);  // complete
  ASSERT_TRUE(a.AddView(View("cam00", 5), 40 * kMs, &out).ok());
  ASSERT_TRUE(a.AddView(View("cam01", 5), 41 * kMs, &out).ok());
  EXPECT_EQ(out.size(), 1u);  // frame 5 waits for cam02
  v1::SilhouetteFrame next = View("cam02", 6);
  next.set_dropped_before(1);
  ASSERT_TRUE(a.AddView(next, 80 * kMs, &out).ok());
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[1].frame_id(), 5u);
  EXPECT_TRUE(out[1].partial());
  ASSERT_EQ(out[1].missing_camera_ids_size(), 1);
  EXPECT_EQ(out[1].missing_camera_ids(0), "cam02");
  EXPECT_EQ(a.summary().settled, 1u);
  EXPECT_EQ(a.summary().in_flight, 1u);  // frame 6 is open
}

// With camera_streams_in_order off, a later view without dropped_before says
// nothing about an earlier frame (the source may reorder a camera's views):
// that frame still waits.
TEST(Assembler, LaterViewWithoutDropsDoesNotSettleAReorderingSource) {
  AssemblerOptions o = Options(2, 1);
  o.camera_streams_in_order = false;
  Assembler a(o);
  std::vector<v1::ViewSet> out;
  ASSERT_TRUE(a.AddView(View("cam00", 1), 0, &out).ok());
  ASSERT_TRUE(a.AddView(View("cam01", 2), 1 * kMs, &out).ok());
  EXPECT_TRUE(out.empty());
  EXPECT_EQ(a.summary().settled, 0u);
}

// In-order camera streams (capture): a camera that delivered frame f + 1 will
// not deliver f, so f closes as soon as its other views are in — no deadline.
TEST(Assembler, ViewOfALaterFrameSettlesTheFrameItsCameraLeftOut) {
  Assembler a(Options(3, 2));
  std::vector<v1::ViewSet> out;
  ASSERT_TRUE(a.AddView(View("cam00", 7), 0, &out).ok());
  ASSERT_TRUE(a.AddView(View("cam01", 7), 1 * kMs, &out).ok());
  EXPECT_TRUE(out.empty());  // waits for cam02
  ASSERT_TRUE(a.AddView(View("cam02", 8), 40 * kMs, &out).ok());
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].frame_id(), 7u);
  EXPECT_TRUE(out[0].partial());
  ASSERT_EQ(out[0].missing_camera_ids_size(), 1);
  EXPECT_EQ(out[0].missing_camera_ids(0), "cam02");
  EXPECT_EQ(a.summary().settled, 1u);
  // cam02's view of frame 7, had it come after all, is late.
  ASSERT_TRUE(a.AddView(View("cam02", 7), 41 * kMs, &out).ok());
  EXPECT_EQ(a.summary().late, 1u);
}

// A camera that stopped delivering (its newest view absent_after_frames ids
// behind) is not waited for: later frames close when the others are in.
TEST(Assembler, AbsentCameraIsNotWaitedFor) {
  AssemblerOptions o = Options(3, 2);
  o.absent_after_frames = 2;
  Assembler a(o);
  std::vector<v1::ViewSet> out;
  for (const char* cam : {"cam00", "cam01", "cam02"}) ASSERT_TRUE(a.AddView(View(cam, 10), 0, &out).ok());
  ASSERT_EQ(out.size(), 1u);
  // cam02 goes silent. Frame 11 (one behind its last view) still waits for it
  // until the deadline...
  ASSERT_TRUE(a.AddView(View("cam00", 11), 40 * kMs, &out).ok());
  ASSERT_TRUE(a.AddView(View("cam01", 11), 41 * kMs, &out).ok());
  EXPECT_EQ(out.size(), 1u);
  EXPECT_EQ(a.NextDeadline(), std::optional<int64_t>(100 * kMs));
  // ...frame 12 does not, and closes frame 11 before it (id order).
  ASSERT_TRUE(a.AddView(View("cam00", 12), 80 * kMs, &out).ok());
  EXPECT_EQ(out.size(), 1u);
  ASSERT_TRUE(a.AddView(View("cam01", 12), 81 * kMs, &out).ok());
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(out[1].frame_id(), 11u);
  EXPECT_EQ(out[2].frame_id(), 12u);
  EXPECT_TRUE(out[2].partial());
  EXPECT_EQ(a.summary().closed_in_order, 1u);
  EXPECT_EQ(a.summary().settled, 1u);
  // Back in step: expected again.
  ASSERT_TRUE(a.AddView(View("cam00", 13), 120 * kMs, &out).ok());
  ASSERT_TRUE(a.AddView(View("cam02", 13), 121 * kMs, &out).ok());
  EXPECT_EQ(out.size(), 3u);  // waits for cam01
  ASSERT_TRUE(a.AddView(View("cam01", 13), 122 * kMs, &out).ok());
  ASSERT_EQ(out.size(), 4u);
  EXPECT_FALSE(out[3].partial());
}

// Frames leave in id order even when a later frame's deadline comes first
// (its first view arrived before any view of the earlier frame).
TEST(Assembler, DeadlineOfALaterFrameClosesTheEarlierFirst) {
  AssemblerOptions o = Options(3, 1);
  o.absent_after_frames = 0;
  Assembler a(o);
  std::vector<v1::ViewSet> out;
  ASSERT_TRUE(a.AddView(View("cam00", 21), 0, &out).ok());
  ASSERT_TRUE(a.AddView(View("cam01", 20), 10 * kMs, &out).ok());
  a.Poll(60 * kMs, &out);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0].frame_id(), 20u);
  EXPECT_EQ(out[1].frame_id(), 21u);
}

// Each ViewSet names the one emitted before it: the ids in between were
// dropped here, so the sequencer need not wait for them; a trigger-count
// restart starts a new sequence.
TEST(Assembler, ViewSetsNameThePreviousEmittedFrame) {
  AssemblerOptions o = Options(2, 2);
  o.restart_gap = 50;
  Assembler a(o);
  std::vector<v1::ViewSet> out;
  auto both = [&](uint64_t f, int64_t t) {
    ASSERT_TRUE(a.AddView(View("cam00", f), t, &out).ok());
    ASSERT_TRUE(a.AddView(View("cam01", f), t, &out).ok());
  };
  both(100, 0);
  ASSERT_TRUE(a.AddView(View("cam00", 101), 1 * kMs, &out).ok());  // 101: one view only
  a.Poll(100 * kMs, &out);                                           // dropped at its deadline
  both(102, 101 * kMs);
  both(103, 102 * kMs);
  both(1, 103 * kMs);  // restart
  ASSERT_EQ(out.size(), 4u);
  EXPECT_FALSE(out[0].has_previous_frame_id());
  EXPECT_EQ(out[1].frame_id(), 102u);
  EXPECT_EQ(out[1].previous_frame_id(), 100u);
  EXPECT_EQ(out[2].previous_frame_id(), 102u);
  EXPECT_EQ(out[3].frame_id(), 1u);
  EXPECT_FALSE(out[3].has_previous_frame_id());
  EXPECT_EQ(a.summary().dropped, 1u);
}

}  // namespace
}  // namespace hullcast::recon

namespace hullcast::recon {
namespace {

// Adaptive deadline: the wait follows the arrival spread of recent frames'
// views (p95 × 1.25 + 3 ms here), late views included, capped by deadline_ns.
TEST(Assembler, AdaptiveDeadlineFollowsTheViewsArrivalSpread) {
  AssemblerOptions o = Options(4, 2);
  o.adaptive_window = 30;
  o.adaptive_min_samples = 20;
  ASSERT_TRUE(o.Validate().ok());
  Assembler a(o);
  std::vector<v1::ViewSet> out;
  uint64_t id = 100;
  int64_t t = 0;
  // Four views over `spread` ms, cam03 last (or not at all when `late` < 0;
  // at `late` ms after the first view when late > spread).
  auto frame = [&](double spread, double late) {
    const double at[4] = {0, spread * 0.3, spread * 0.6, late >= 0 ? late : spread};
    for (int c = 0; c < 3; ++c) {
      ASSERT_TRUE(a.AddMessage("cam0" + std::to_string(c), Bytes(View("cam0" + std::to_string(c), id)),
                               t + static_cast<int64_t>(at[c] * kMs), &out).ok());
    }
    if (late >= 0) {
      // Poll up to the view's arrival: the deadline may close the frame first.
      a.Poll(t + static_cast<int64_t>(at[3] * kMs) - 1, &out);
      ASSERT_TRUE(a.AddMessage("cam03", Bytes(View("cam03", id)), t + static_cast<int64_t>(at[3] * kMs), &out).ok());
    }
    ++id;
    t += 40 * kMs;
  };
  // Too few frames yet: the fixed deadline.
  for (int i = 0; i < 19; ++i) frame(10, 10);
  EXPECT_EQ(a.CurrentDeadline(), 60 * kMs);
  frame(10, 10);
  EXPECT_EQ(a.CurrentDeadline(), 15'500'000);  // 1.25 × 10 ms + 3 ms
  EXPECT_NEAR(a.summary().deadline_ms, 15.5, 1e-9);
  EXPECT_EQ(a.summary().complete, 20u);
  // A frame without cam03 waits 15.5 ms after its first view, not 60.
  out.clear();
  const int64_t first = t;
  frame(10, -1);
  EXPECT_TRUE(out.empty());
  a.Poll(first + 15'500'000 - 1, &out);
  EXPECT_TRUE(out.empty());
  a.Poll(first + 15'500'000, &out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_THAT(out[0].missing_camera_ids(), ElementsAre("cam03"));
  // cam03 starts arriving 40 ms after the others: its first views are late
  // (cut off by the short deadline), but they count, and the deadline grows
  // until its views make the frame again.
  out.clear();
  for (int i = 0; i < 3; ++i) frame(10, 40);
  EXPECT_GE(a.summary().late, 2u);
  EXPECT_EQ(a.CurrentDeadline(), 53 * kMs);  // 1.25 × 40 ms + 3 ms
  const uint64_t complete = a.summary().complete;
  frame(10, 40);
  EXPECT_EQ(a.summary().complete, complete + 1);
  // Spreads beyond the cap: deadline_ns.
  for (int i = 0; i < 5; ++i) frame(10, 100);
  EXPECT_EQ(a.CurrentDeadline(), 60 * kMs);
  // Tight spreads again: the window forgets, down to the minimum (8 ms).
  for (int i = 0; i < 30; ++i) frame(1, 1);
  EXPECT_EQ(a.CurrentDeadline(), 8 * kMs);
}

TEST(Assembler, FixedDeadlineWhenAdaptiveIsOffAndBadAdaptiveOptionsAreRefused) {
  Assembler a(Options(2, 2));
  std::vector<v1::ViewSet> out;
  for (uint64_t i = 0; i < 50; ++i) {
    ASSERT_TRUE(a.AddMessage("cam00", Bytes(View("cam00", i)), int64_t(i) * 40 * kMs, &out).ok());
    ASSERT_TRUE(a.AddMessage("cam01", Bytes(View("cam01", i)), int64_t(i) * 40 * kMs + kMs, &out).ok());
  }
  EXPECT_EQ(out.size(), 50u);
  EXPECT_EQ(a.CurrentDeadline(), 60 * kMs);
  AssemblerOptions o = Options(2, 2);
  o.adaptive_window = 10;
  o.adaptive_min_samples = 11;
  EXPECT_FALSE(o.Validate().ok());
  o.adaptive_min_samples = 5;
  o.adaptive_quantile = 0;
  EXPECT_FALSE(o.Validate().ok());
  o.adaptive_quantile = 0.9;
  o.adaptive_factor = 0.5;
  EXPECT_FALSE(o.Validate().ok());
  o.adaptive_factor = 1;
  o.adaptive_min_ns = 0;
  EXPECT_FALSE(o.Validate().ok());
  o.adaptive_min_ns = kMs;
  EXPECT_TRUE(o.Validate().ok());
}

}  // namespace
}  // namespace hullcast::recon
