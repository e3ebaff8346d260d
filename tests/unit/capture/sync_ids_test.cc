// Frame-id assignment without hardware (capture/sync.h): GVSP block id deltas,
// the per-camera trigger ledger (lost frames, failed triggers, stray frames,
// reopen), and timestamp slots for Line0 / free run.
#include <gtest/gtest.h>

#include <random>

#include "capture/sync.h"

namespace hullcast::capture {
namespace {

TEST(GvspBlockDelta, CountsAcrossTheWrapThatSkipsZero) {
  EXPECT_EQ(GvspBlockDelta(100, 101), 1);
  EXPECT_EQ(GvspBlockDelta(100, 100), 0);
  EXPECT_EQ(GvspBlockDelta(100, 103), 3);
  EXPECT_EQ(GvspBlockDelta(65535, 1), 1);   // 0 is never sent
  EXPECT_EQ(GvspBlockDelta(65534, 2), 3);
  EXPECT_EQ(GvspBlockDelta(101, 100), -1);
  EXPECT_EQ(GvspBlockDelta(2, 65535), -2);
}

TEST(TriggerLedger, EachFrameTakesItsTriggersId) {
  TriggerLedger l;
  uint64_t block = 65530;  // near the wrap, as Aravis' fake camera starts
  for (uint64_t n = 0; n < 20; ++n) {
    l.Sent(n, 0);
    auto id = l.Arrived(block, 0);
    ASSERT_TRUE(id.has_value());
    EXPECT_EQ(*id, n);
    block = block == 65535 ? 1 : block + 1;
  }
  EXPECT_EQ(l.counters().assigned, 20u);
  EXPECT_EQ(l.counters().lost, 0u);
}

// Frames lost on the wire still advance the block id: the next frame skips the
// lost triggers (counted) and keeps its own id, even with frames queued.
TEST(TriggerLedger, LostFramesDoNotShiftLaterIds) {
  TriggerLedger l;
  for (uint64_t n = 0; n < 10; ++n) l.Sent(n, 0);
  EXPECT_EQ(l.Arrived(500, 0), std::optional<uint64_t>(0));
  EXPECT_EQ(l.Arrived(501, 0), std::optional<uint64_t>(1));
  EXPECT_EQ(l.Arrived(504, 0), std::optional<uint64_t>(4));  // 2, 3 lost
  EXPECT_EQ(l.counters().lost, 2u);
  EXPECT_EQ(l.Arrived(505, 0), std::optional<uint64_t>(5));
  EXPECT_EQ(l.pending(), 4u);
}

// A trigger the camera never saw leaves no frame and no block id: the camera's
// later frames carry its own frame count (what the simulator records as the
// trigger index), and triggers up to it are retired.
TEST(TriggerLedger, IdsFollowTheCamerasFrameCount) {
  TriggerLedger l;
  l.Sent(0, 0);
  EXPECT_EQ(l.Arrived(10, 0), std::optional<uint64_t>(0));
  l.Sent(1, 0);
  l.Sent(2, 0);
  EXPECT_EQ(l.Arrived(11, 0), std::optional<uint64_t>(1));
  EXPECT_EQ(l.pending(), 1u);
  l.Unsend(2);  // the write of trigger 2 failed
  EXPECT_EQ(l.pending(), 0u);
  EXPECT_EQ(l.counters().lost, 0u);
}

TEST(TriggerLedger, StrayAndBackwardFramesAreMismatchesNeverIds) {
  TriggerLedger l;
  // A frame nobody triggered (free-running camera, another client).
  EXPECT_FALSE(l.Arrived(7, 0).has_value());
  EXPECT_EQ(l.counters().mismatched, 1u);
  l.Sent(0, 0);
  EXPECT_EQ(l.Arrived(8, 0), std::optional<uint64_t>(0));
  l.Sent(1, 0);
  // Repeated block id: not published.
  EXPECT_FALSE(l.Arrived(8, 0).has_value());
  EXPECT_EQ(l.counters().mismatched, 2u);
  // Re-anchored: the next frame answers the pending trigger 1.
  EXPECT_EQ(l.Arrived(9, 0), std::optional<uint64_t>(1));
  // Block id jumps past every trigger sent: no trustworthy id.
  l.Sent(2, 0);
  EXPECT_FALSE(l.Arrived(20, 0).has_value());
  EXPECT_EQ(l.counters().mismatched, 3u);
  EXPECT_EQ(l.pending(), 0u);
}

TEST(TriggerLedger, ResetAfterReopenCountsPendingAsLost) {
  TriggerLedger l;
  l.Sent(0, 0);
  l.Sent(1, 0);
  EXPECT_EQ(l.Arrived(65400, 0), std::optional<uint64_t>(0));
  l.Reset();  // camera rebooted: ids restart, trigger 1's frame is gone
  EXPECT_EQ(l.counters().lost, 1u);
  l.Sent(7, 0);
  EXPECT_EQ(l.Arrived(65400, 0), std::optional<uint64_t>(7));
}

TEST(TriggerLedger, BoundedAndExpiring) {
  TriggerLedger l(4);
  for (uint64_t n = 0; n < 10; ++n) l.Sent(n, static_cast<int64_t>(n));
  EXPECT_EQ(l.pending(), 4u);
  EXPECT_EQ(l.counters().lost, 6u);
  EXPECT_EQ(l.ExpireOlderThan(9, 1), 2u);  // sent at 6 and 7
  EXPECT_EQ(l.pending(), 2u);
}

// Random drops: whatever the camera loses, every id handed out is the trigger
// the frame answered, and assigned + lost = triggers.
TEST(TriggerLedger, RandomDropsNeverGiveAWrongId) {
  std::mt19937 rng(42);
  std::bernoulli_distribution drop(0.2);
  TriggerLedger l(1000);
  uint64_t block = 65000, received = 0;
  for (uint64_t n = 0; n < 2000; ++n) {
    l.Sent(n, 0);
    block = block == 65535 ? 1 : block + 1;  // the camera produced frame n
    if (drop(rng)) continue;                 // lost on the wire
    auto id = l.Arrived(block, 0);
    ASSERT_TRUE(id.has_value());
    ASSERT_EQ(*id, n);
    ++received;
  }
  EXPECT_EQ(l.counters().assigned, received);
  EXPECT_EQ(l.counters().assigned + l.counters().lost + l.pending(), 2000u);
}

TEST(TimestampSlotter, IdsFromSlotsWithinTolerance) {
  SlotOptions o;
  o.epoch_ns = 1000;
  o.period_ns = 40e6;
  o.tolerance = 0.25;
  ASSERT_TRUE(o.Validate().ok());
  TimestampSlotter s(o);
  EXPECT_EQ(s.Assign(1000 + 5'000'000), std::optional<uint64_t>(0));
  EXPECT_EQ(s.Assign(1000 + 40'000'000 - 3'000'000), std::optional<uint64_t>(1));
  // Halfway between slots: ambiguous.
  EXPECT_FALSE(s.Assign(1000 + 100'000'000).has_value());
  EXPECT_EQ(s.counters().mismatched, 1u);
  // Second frame in slot 1: duplicate.
  EXPECT_FALSE(s.Assign(1000 + 41'000'000).has_value());
  EXPECT_EQ(s.counters().duplicates, 1u);
  EXPECT_EQ(s.Assign(1000 + 160'000'000), std::optional<uint64_t>(4));  // 2, 3 lost
  EXPECT_EQ(s.counters().lost, 2u);
  // Older than the newest slot: out of order.
  EXPECT_FALSE(s.Assign(1000 + 120'000'000).has_value());
  SlotOptions bad = o;
  bad.tolerance = 0.5;
  EXPECT_FALSE(bad.Validate().ok());
}

}  // namespace
}  // namespace hullcast::capture
