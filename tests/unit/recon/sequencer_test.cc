// Sequencer logic without sockets: order restoration, the reorder window, the
// wait limit on an injected clock, late and duplicate frames, bad input.
#include "recon/sequencer.h"

#include <algorithm>
#include <numeric>
#include <optional>
#include <random>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace hullcast::recon {
namespace {

using ::testing::ElementsAre;
using ::testing::ElementsAreArray;

constexpr int64_t kMs = 1'000'000;

v1::MeshFrame Mesh(uint64_t id, bool partial = false) {
  v1::MeshFrame m;
  m.set_schema_version(proto::kSchemaVersion);
  m.set_frame_id(id);
  for (float v : {0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f}) m.add_vertices(v);
  for (uint32_t i : {0u, 2u, 1u, 0u, 1u, 3u, 0u, 3u, 2u, 1u, 2u, 3u}) m.add_faces(i);
  m.mutable_stats()->set_closed(true);
  m.mutable_stats()->set_manifold(true);
  m.mutable_stats()->set_partial(partial);
  return m;
}

std::vector<uint64_t> Ids(const std::vector<v1::MeshFrame>& frames) {
  std::vector<uint64_t> out;
  for (const auto& f : frames) out.push_back(f.frame_id());
  return out;
}

SequencerOptions Options(size_t window, int64_t wait_ms) {
  SequencerOptions o;
  o.reorder_window = window;
  o.max_wait_ns = wait_ms * kMs;
  return o;
}

TEST(SequencerOptions, Validate) {
  EXPECT_TRUE(SequencerOptions{}.Validate().ok());
  EXPECT_FALSE(Options(0, 10).Validate().ok());
  EXPECT_FALSE(Options(4, -1).Validate().ok());
}

TEST(Sequencer, FirstFrameWaitsThenSuccessorsGoAtOnce) {
  Sequencer s(Options(4, 100), [] { return int64_t{42}; });
  std::vector<v1::MeshFrame> out;
  s.Add(Mesh(10), 0, &out);
  EXPECT_TRUE(out.empty());  // nothing published yet: an earlier frame may still come
  EXPECT_EQ(s.NextDeadline(), std::optional<int64_t>(100 * kMs));
  s.Add(Mesh(9), 5 * kMs, &out);
  // The head is now frame 9, which arrived at 5 ms: it waits until 105 ms.
  EXPECT_EQ(s.NextDeadline(), std::optional<int64_t>(105 * kMs));
  s.Poll(104 * kMs, &out);
  EXPECT_TRUE(out.empty());
  s.Poll(105 * kMs, &out);
  EXPECT_THAT(Ids(out), ElementsAre(9, 10));
  EXPECT_EQ(out[0].times().published_wall_ns(), 42);
  out.clear();
  s.Add(Mesh(11), 106 * kMs, &out);
  EXPECT_THAT(Ids(out), ElementsAre(11));
  EXPECT_EQ(s.summary().published, 3u);
  EXPECT_EQ(s.summary().gaps, 0u);
}

TEST(Sequencer, RestoresOrderOfShuffledFrames) {
  // Two workers finishing alternately out of order, as a pool does.
  Sequencer s(Options(8, 1000));
  std::vector<v1::MeshFrame> out;
  const std::vector<uint64_t> arrival = {1, 0, 3, 2, 5, 4, 7, 6, 9, 8};
  for (size_t i = 0; i < arrival.size(); ++i) s.Add(Mesh(arrival[i]), static_cast<int64_t>(i) * kMs, &out);
  s.Poll(2000 * kMs, &out);
  std::vector<uint64_t> expected(10);
  std::iota(expected.begin(), expected.end(), 0);
  EXPECT_THAT(Ids(out), ElementsAreArray(expected));
  EXPECT_EQ(s.summary().late, 0u);
  EXPECT_EQ(s.summary().gaps, 0u);
}

TEST(Sequencer, RandomPermutationsWithinTheWindowComeOutSorted) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 50; ++trial) {
    Sequencer s(Options(6, 1000));
    std::vector<uint64_t> ids(200);
    std::iota(ids.begin(), ids.end(), 1000);
    // Shuffle inside blocks of 5 (displacement < window).
    for (size_t b = 0; b < ids.size(); b += 5) std::shuffle(ids.begin() + b, ids.begin() + b + 5, rng);
    std::vector<v1::MeshFrame> out;
    int64_t t = 0;
    for (uint64_t id : ids) s.Add(Mesh(id), t += kMs, &out);
    s.Flush(t, &out);
    std::vector<uint64_t> got = Ids(out);
    ASSERT_TRUE(std::is_sorted(got.begin(), got.end()));
    // Displacements stay below the window, so nothing is late or skipped.
    EXPECT_EQ(got.size(), 200u);
    EXPECT_EQ(s.summary().late, 0u);
    EXPECT_EQ(s.summary().gaps, 0u);
  }
}

TEST(Sequencer, GapIsSkippedAfterMaxWait) {
  Sequencer s(Options(8, 100));
  std::vector<v1::MeshFrame> out;
  s.Add(Mesh(0), 0, &out);
  s.Poll(100 * kMs, &out);
  ASSERT_THAT(Ids(out), ElementsAre(0));
  out.clear();
  s.Add(Mesh(2), 110 * kMs, &out);  // frame 1 was dropped upstream
  s.Add(Mesh(3), 120 * kMs, &out);
  EXPECT_TRUE(out.empty());
  s.Poll(209 * kMs, &out);
  EXPECT_TRUE(out.empty());
  s.Poll(210 * kMs, &out);
  EXPECT_THAT(Ids(out), ElementsAre(2, 3));
  EXPECT_EQ(s.summary().gaps, 1u);
  // Frame 1 turns up after 2 was published: too late.
  out.clear();
  s.Add(Mesh(1), 300 * kMs, &out);
  EXPECT_TRUE(out.empty());
  EXPECT_EQ(s.summary().late, 1u);
}

TEST(Sequencer, FullWindowReleasesPastTheGap) {
  Sequencer s(Options(3, 1'000'000));
  std::vector<v1::MeshFrame> out;
  s.Add(Mesh(0), 0, &out);
  s.Flush(0, &out);
  out.clear();
  for (uint64_t id : {2, 3, 4}) s.Add(Mesh(id), 0, &out);
  EXPECT_TRUE(out.empty());
  EXPECT_EQ(s.summary().held, 3u);
  s.Add(Mesh(5), 0, &out);  // 4 held > window 3: release the head and what follows it
  EXPECT_THAT(Ids(out), ElementsAre(2, 3, 4, 5));
  EXPECT_EQ(s.summary().gaps, 1u);
  EXPECT_EQ(s.summary().held, 0u);
}

TEST(Sequencer, DuplicatesAreDropped) {
  Sequencer s(Options(4, 100));
  std::vector<v1::MeshFrame> out;
  s.Add(Mesh(0), 0, &out);
  s.Add(Mesh(0), 1, &out);  // held duplicate
  s.Poll(100 * kMs, &out);
  s.Add(Mesh(0), 101 * kMs, &out);  // published duplicate
  EXPECT_THAT(Ids(out), ElementsAre(0));
  EXPECT_EQ(s.summary().duplicates, 2u);
  EXPECT_EQ(s.summary().late, 0u);
}

TEST(Sequencer, BadPayloadsAreCounted) {
  Sequencer s(Options(4, 0));
  std::vector<v1::MeshFrame> out;
  EXPECT_FALSE(s.AddMessage(std::string("\x12\xff\xff\xff\xff\x0f", 6), 0, &out).ok());
  v1::MeshFrame bad = Mesh(1);
  bad.add_faces(99);  // face array not a multiple of 3, index out of range
  EXPECT_FALSE(s.AddMessage(bad.SerializeAsString(), 0, &out).ok());
  v1::MeshFrame v2 = Mesh(1);
  v2.set_schema_version(2);
  EXPECT_FALSE(s.AddMessage(v2.SerializeAsString(), 0, &out).ok());
  EXPECT_EQ(s.summary().bad, 3u);
  EXPECT_TRUE(out.empty());
  ASSERT_TRUE(s.AddMessage(Mesh(1, true).SerializeAsString(), 0, &out).ok());
  EXPECT_THAT(Ids(out), ElementsAre(1));  // max_wait 0: released at once
  EXPECT_EQ(s.summary().partial, 1u);
}

TEST(Sequencer, RestartOfTheTriggerCount) {
  SequencerOptions o = Options(4, 0);
  o.restart_gap = 100;
  Sequencer s(o);
  std::vector<v1::MeshFrame> out;
  for (uint64_t id = 5000; id < 5003; ++id) s.Add(Mesh(id), 0, &out);
  s.Add(Mesh(0), 0, &out);
  s.Add(Mesh(1), 0, &out);
  EXPECT_THAT(Ids(out), ElementsAre(5000, 5001, 5002, 0, 1));
  EXPECT_EQ(s.summary().restarts, 1u);
  EXPECT_EQ(s.summary().late, 0u);
}

}  // namespace
}  // namespace hullcast::recon

namespace hullcast::recon {
namespace {

v1::MeshFrame TimedMesh(uint64_t id, int64_t assembled_ms, int64_t recon_end_ms) {
  v1::MeshFrame m = Mesh(id);
  m.mutable_times()->set_assembled_wall_ns(assembled_ms * kMs);
  m.mutable_times()->set_recon_end_wall_ns(recon_end_ms * kMs);
  return m;
}

// With frame times, a missing predecessor is waited for about twice the
// longest recent worker-pool time, not max_wait.
TEST(Sequencer, AdaptiveWaitFollowsTheWorkerPoolTime) {
  SequencerOptions o = Options(8, 250);
  o.wait_factor = 2.0;
  o.min_wait_ns = 5 * kMs;
  o.wait_slack_ns = 0;
  Sequencer s(o);
  std::vector<v1::MeshFrame> out;
  EXPECT_EQ(s.WaitNs(), 250 * kMs);  // nothing known yet
  s.Add(TimedMesh(1, 2, 10), 10 * kMs, &out);
  EXPECT_EQ(s.WaitNs(), 16 * kMs);
  s.Poll(26 * kMs, &out);  // the first frame waited 16 ms for an earlier one
  ASSERT_THAT(Ids(out), ElementsAre(1u));
  // Frame 2 never comes (dropped upstream); frame 3 is released 16 ms after it arrived.
  s.Add(TimedMesh(3, 80, 86), 90 * kMs, &out);
  EXPECT_EQ(s.NextDeadline(), std::optional<int64_t>(106 * kMs));
  s.Poll(105 * kMs, &out);
  EXPECT_EQ(out.size(), 1u);
  s.Poll(106 * kMs, &out);
  EXPECT_THAT(Ids(out), ElementsAre(1u, 3u));
  EXPECT_EQ(s.summary().gaps, 1u);
  // A predecessor that is merely slower than its successor is still waited for.
  s.Add(TimedMesh(5, 160, 165), 170 * kMs, &out);
  s.Add(TimedMesh(4, 120, 171), 172 * kMs, &out);
  EXPECT_THAT(Ids(out), ElementsAre(1u, 3u, 4u, 5u));
  // The floor and the ceiling hold.
  o.min_wait_ns = 5 * kMs;
  Sequencer fast(o);
  fast.Add(TimedMesh(1, 1, 2), 0, &out);
  EXPECT_EQ(fast.WaitNs(), 5 * kMs);
  Sequencer slow(o);
  slow.Add(TimedMesh(1, 1, 401), 0, &out);
  EXPECT_EQ(slow.WaitNs(), 250 * kMs);
  o.wait_slack_ns = 60 * kMs;  // an assembler that does not emit in order
  Sequencer slack(o);
  slack.Add(TimedMesh(1, 2, 10), 0, &out);
  EXPECT_EQ(slack.WaitNs(), 76 * kMs);
  o.adaptive_wait = false;
  Sequencer fixed(o);
  fixed.Add(TimedMesh(1, 2, 10), 0, &out);
  EXPECT_EQ(fixed.WaitNs(), 250 * kMs);
}

// The wait runs from the head's assembled time (its predecessor left the
// assembler before it), read on the sequencer's clock; an implausible
// assembled time (ahead of the clock, or older than max_wait) falls back to
// the arrival.
TEST(Sequencer, WaitRunsFromTheHeadsAssembledTime) {
  SequencerOptions o = Options(8, 250);
  o.wait_factor = 2.0;
  o.min_wait_ns = 5 * kMs;
  o.wait_slack_ns = 0;
  int64_t wall = 0;  // the wall clock tracks now_ns here
  Sequencer s(o, [&] { return wall; });
  std::vector<v1::MeshFrame> out;
  wall = 30 * kMs;
  s.Add(TimedMesh(1, 20, 28), 30 * kMs, &out);  // pool time 8 ms: wait 16 ms from 20 ms
  EXPECT_EQ(s.NextDeadline(), std::optional<int64_t>(36 * kMs));
  wall = 36 * kMs;
  s.Poll(36 * kMs, &out);
  ASSERT_THAT(Ids(out), ElementsAre(1u));
  // Frame 2 dropped upstream: frame 3 (assembled at 60, here at 68) goes at 76, not 84.
  wall = 68 * kMs;
  s.Add(TimedMesh(3, 60, 66), 68 * kMs, &out);
  EXPECT_EQ(s.NextDeadline(), std::optional<int64_t>(76 * kMs));
  wall = 76 * kMs;
  s.Poll(76 * kMs, &out);
  EXPECT_THAT(Ids(out), ElementsAre(1u, 3u));
  // Assembled "in the future" (another host's clock ahead): from the arrival.
  wall = 100 * kMs;
  s.Add(TimedMesh(5, 150, 156), 100 * kMs, &out);
  EXPECT_EQ(s.NextDeadline(), std::optional<int64_t>(116 * kMs));
}

// The assembler names the frame it emitted before each one: ids in between
// were dropped there (too few views) and are not waited for; a frame whose
// predecessor is still being built waits as before.
TEST(Sequencer, FramesTheAssemblerNeverEmittedAreNotWaitedFor) {
  Sequencer s(Options(8, 250));
  std::vector<v1::MeshFrame> out;
  auto after = [](uint64_t id, uint64_t previous) {
    v1::MeshFrame m = Mesh(id);
    m.set_previous_assembled_frame_id(previous);
    return m;
  };
  s.Add(Mesh(1), 0, &out);
  s.Poll(250 * kMs, &out);
  ASSERT_THAT(Ids(out), ElementsAre(1u));
  // 2 and 3 dropped by the assembler: 4 goes at once.
  s.Add(after(4, 1), 260 * kMs, &out);
  EXPECT_THAT(Ids(out), ElementsAre(1u, 4u));
  // 6 (after 5) before 5: waits for 5, which then releases both.
  s.Add(after(6, 5), 270 * kMs, &out);
  EXPECT_THAT(Ids(out), ElementsAre(1u, 4u));
  s.Add(after(5, 4), 280 * kMs, &out);
  EXPECT_THAT(Ids(out), ElementsAre(1u, 4u, 5u, 6u));
  // 8 after 7 (7 lost in a worker): the normal wait.
  s.Add(after(8, 7), 290 * kMs, &out);
  EXPECT_EQ(out.size(), 4u);
  s.Poll(290 * kMs + 250 * kMs, &out);
  EXPECT_THAT(Ids(out), ElementsAre(1u, 4u, 5u, 6u, 8u));
  EXPECT_EQ(s.summary().gaps, 3u);
  EXPECT_EQ(s.summary().known_gaps, 2u);
  // A "previous" at or above the frame's own id (another sequence) is ignored.
  s.Add(after(10, 12), 600 * kMs, &out);
  EXPECT_EQ(out.size(), 5u);
}

// Gap notice: every published frame names the one published before it.
TEST(Sequencer, PublishedFramesNameTheirPredecessor) {
  Sequencer s(Options(8, 100));
  std::vector<v1::MeshFrame> out;
  for (uint64_t id : {3u, 4u, 6u}) {
    v1::MeshFrame m = Mesh(id);
    m.set_previous_assembled_frame_id(id == 6 ? 4 : id - 1);
    s.Add(std::move(m), 0, &out);
  }
  s.Poll(100 * kMs, &out);
  ASSERT_THAT(Ids(out), ElementsAre(3u, 4u, 6u));
  EXPECT_FALSE(out[0].has_previous_frame_id());
  EXPECT_EQ(out[1].previous_frame_id(), 3u);
  EXPECT_EQ(out[2].previous_frame_id(), 4u);
  for (const auto& m : out) EXPECT_FALSE(m.has_previous_assembled_frame_id());
}

// A worker's drop notice (stale or failed ViewSet) settles the frame: the
// frames behind it go at once instead of waiting for a frame that never
// comes, nothing is published for it, and the next frame names the last one
// actually published.
v1::MeshFrame Notice(uint64_t id, std::optional<uint64_t> previous_assembled = std::nullopt) {
  v1::MeshFrame m;
  m.set_schema_version(proto::kSchemaVersion);
  m.set_frame_id(id);
  if (previous_assembled) m.set_previous_assembled_frame_id(*previous_assembled);
  return m;
}

TEST(Sequencer, DropNoticeReleasesTheFramesBehindItAtOnce) {
  Sequencer s(Options(8, 1000));
  std::vector<v1::MeshFrame> out;
  s.Add(Mesh(1), 0, &out);
  s.Poll(1000 * kMs, &out);
  s.Add(Mesh(2), 1001 * kMs, &out);
  ASSERT_THAT(Ids(out), ElementsAre(1u, 2u));
  // 4 and 5 finished while 3 is still in a worker: they wait for it.
  s.Add(Mesh(4), 1002 * kMs, &out);
  s.Add(Mesh(5), 1003 * kMs, &out);
  s.Poll(1500 * kMs, &out);
  EXPECT_THAT(Ids(out), ElementsAre(1u, 2u));
  EXPECT_EQ(s.summary().held, 2u);
  // The worker gives 3 up: 4 and 5 go now, 500 ms before the wait ends.
  s.AddDropped(Notice(3), 1500 * kMs, &out);
  ASSERT_THAT(Ids(out), ElementsAre(1u, 2u, 4u, 5u));
  EXPECT_EQ(out[2].previous_frame_id(), 2u);  // clients see that 3 is missing
  EXPECT_EQ(out[3].previous_frame_id(), 4u);
  EXPECT_EQ(s.summary().worker_dropped, 1u);
  EXPECT_EQ(s.summary().gaps, 0u);  // not skipped by a wait: settled
  EXPECT_EQ(s.summary().published, 4u);
  EXPECT_EQ(s.summary().received, 4u);  // notices are not frames
  EXPECT_EQ(s.last_settled(), std::optional<uint64_t>(5));
  EXPECT_EQ(s.last_published(), std::optional<uint64_t>(5));
  EXPECT_FALSE(s.NextDeadline().has_value());
  // A notice ahead of its successors settles at once (it is the successor):
  // the next frame does not wait either.
  s.AddDropped(Notice(6), 1600 * kMs, &out);
  EXPECT_EQ(s.last_settled(), std::optional<uint64_t>(6));
  EXPECT_EQ(s.last_published(), std::optional<uint64_t>(5));
  s.Add(Mesh(7), 1601 * kMs, &out);
  ASSERT_THAT(Ids(out), ElementsAre(1u, 2u, 4u, 5u, 7u));
  EXPECT_EQ(out[4].previous_frame_id(), 5u);
  EXPECT_EQ(s.summary().worker_dropped, 2u);
}

// A notice carries the assembler's previous frame like a MeshFrame does, so
// a run of dropped frames after ids the assembler never emitted settles in
// one go; a notice behind a gap waits like a frame.
TEST(Sequencer, DropNoticesChainThroughTheAssemblersPreviousFrame) {
  Sequencer s(Options(8, 250));
  std::vector<v1::MeshFrame> out;
  s.Add(Mesh(10), 0, &out);
  s.Poll(250 * kMs, &out);
  ASSERT_THAT(Ids(out), ElementsAre(10u));
  // 11 dropped by the assembler; 12 and 13 dropped by workers; 14 built.
  v1::MeshFrame m14 = Mesh(14);
  m14.set_previous_assembled_frame_id(13);
  s.Add(m14, 260 * kMs, &out);
  s.AddDropped(Notice(13, 12), 261 * kMs, &out);
  EXPECT_THAT(Ids(out), ElementsAre(10u));  // 12 may still come
  s.AddDropped(Notice(12, 10), 262 * kMs, &out);
  ASSERT_THAT(Ids(out), ElementsAre(10u, 14u));
  EXPECT_EQ(out[1].previous_frame_id(), 10u);
  EXPECT_EQ(s.summary().worker_dropped, 2u);
  EXPECT_EQ(s.summary().gaps, 1u);
  EXPECT_EQ(s.summary().known_gaps, 1u);
  // A notice behind a real gap (15 lost with a worker) waits for 15 like a
  // frame would, then settles; 17 goes with it.
  s.AddDropped(Notice(16, 15), 300 * kMs, &out);
  v1::MeshFrame m17 = Mesh(17);
  m17.set_previous_assembled_frame_id(16);
  s.Add(m17, 301 * kMs, &out);
  EXPECT_EQ(out.size(), 2u);
  EXPECT_EQ(s.NextDeadline(), std::optional<int64_t>(550 * kMs));
  s.Poll(550 * kMs, &out);
  ASSERT_THAT(Ids(out), ElementsAre(10u, 14u, 17u));
  EXPECT_EQ(out[2].previous_frame_id(), 14u);
  EXPECT_EQ(s.summary().gaps, 2u);
  EXPECT_EQ(s.summary().worker_dropped, 3u);
}

// Notices that come too late, twice, or malformed are counted, never published.
TEST(Sequencer, LateDuplicateAndBadDropNotices) {
  Sequencer s(Options(8, 100));
  std::vector<v1::MeshFrame> out;
  s.Add(Mesh(1), 0, &out);
  s.Poll(100 * kMs, &out);
  s.Add(Mesh(3), 110 * kMs, &out);
  s.Poll(210 * kMs, &out);  // gave up waiting for 2
  ASSERT_THAT(Ids(out), ElementsAre(1u, 3u));
  s.AddDropped(Notice(2), 220 * kMs, &out);
  EXPECT_EQ(s.summary().late_notices, 1u);
  EXPECT_EQ(s.summary().worker_dropped, 0u);
  s.Add(Mesh(5), 230 * kMs, &out);
  s.AddDropped(Notice(5), 231 * kMs, &out);  // 5 is held already
  EXPECT_EQ(s.summary().duplicates, 1u);
  EXPECT_TRUE(s.AddDropNoticeMessage(Notice(4).SerializeAsString(), 232 * kMs, &out).ok());
  ASSERT_THAT(Ids(out), ElementsAre(1u, 3u, 5u));
  EXPECT_EQ(s.summary().worker_dropped, 1u);
  // Garbage, a wrong schema version, or a notice with geometry: bad.
  EXPECT_FALSE(s.AddDropNoticeMessage("\xff", 240 * kMs, &out).ok());
  v1::MeshFrame old = Notice(6);
  old.set_schema_version(99);
  EXPECT_FALSE(s.AddDropNoticeMessage(old.SerializeAsString(), 241 * kMs, &out).ok());
  EXPECT_FALSE(s.AddDropNoticeMessage(Mesh(6).SerializeAsString(), 242 * kMs, &out).ok());
  EXPECT_EQ(s.summary().bad, 3u);
  EXPECT_EQ(s.last_settled(), std::optional<uint64_t>(5));
  EXPECT_EQ(out.size(), 3u);
}

// An empty hull (nothing in view) is a valid frame: counted as empty, not as
// not closed, although EPVH's closed flag is false for it.
TEST(Sequencer, EmptyHullsAreCountedApartFromNotClosedOnes) {
  Sequencer s(Options(8, 100));
  std::vector<v1::MeshFrame> out;
  v1::MeshFrame empty;
  empty.set_schema_version(proto::kSchemaVersion);
  empty.set_frame_id(1);
  empty.mutable_stats()->set_closed(false);
  empty.mutable_stats()->set_manifold(true);
  s.Add(empty, 0, &out);
  s.Poll(100 * kMs, &out);
  v1::MeshFrame open = Mesh(2);
  open.mutable_stats()->set_closed(false);
  s.Add(open, 101 * kMs, &out);
  s.Add(Mesh(3), 102 * kMs, &out);
  ASSERT_THAT(Ids(out), ElementsAre(1u, 2u, 3u));
  EXPECT_EQ(s.summary().empty, 1u);
  EXPECT_EQ(s.summary().not_closed, 1u);
  EXPECT_EQ(s.summary().published, 3u);
  EXPECT_NE(s.summary().ToString().find("empty 1"), std::string::npos);
}

}  // namespace
}  // namespace hullcast::recon
