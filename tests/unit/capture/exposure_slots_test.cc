// Frame ids from exposure stamps on the room clock (capture/sync.h
// ExposureSlotter): cameras that fold, ignore or delay triggers, stale and
// repeated frames, a clock that is not the room's, reopen. The rule checked in
// every case: an id handed out is the instant the view was exposed at (within
// the tolerance after it), or there is none.
#include <gtest/gtest.h>

#include <random>

#include "capture/capture_daemon.h"
#include "capture/sync.h"
#include "core/config.h"

namespace hullcast::capture {
namespace {

constexpr int64_t kMs = 1'000'000;
constexpr int64_t kPeriod = 40 * kMs;        // 25 Hz
constexpr int64_t kEpoch = 1'765'000'000'000'000'000;  // a wall-clock origin (ns)

ExposureSlotter Make() {
  ExposureSlotOptions o;
  o.epoch_ns = kEpoch;
  o.period_ns = static_cast<double>(kPeriod);
  EXPECT_TRUE(o.Validate().ok());
  return ExposureSlotter(o);
}
int64_t At(int64_t n, int64_t after_ms = 0) { return kEpoch + n * kPeriod + after_ms * kMs; }

TEST(ExposureSlots, OptionsAreValidated) {
  ExposureSlotOptions o;
  EXPECT_TRUE(o.Validate().ok());
  o.tolerance = 0.5;
  EXPECT_FALSE(o.Validate().ok());
  o = {};
  o.early_ns = -1;
  EXPECT_FALSE(o.Validate().ok());
  o = {};
  o.period_ns = 0;
  EXPECT_FALSE(o.Validate().ok());
}

TEST(ExposureSlots, EachFrameGetsTheInstantItWasExposedAt) {
  ExposureSlotter s = Make();
  for (int64_t n = 0; n < 20; ++n) {
    s.Sent(static_cast<uint64_t>(n), At(n, 0));
    const auto id = s.Arrived(At(n, 3), At(n, 9));
    ASSERT_TRUE(id.has_value()) << s.last_reason();
    EXPECT_EQ(*id, static_cast<uint64_t>(n));
  }
  EXPECT_EQ(s.counters().assigned, 20u);
  EXPECT_EQ(s.counters().lost, 0u);
  EXPECT_EQ(s.pending(), 0u);
}

TEST(ExposureSlots, AFoldedTriggerCostsOnlyItsOwnView) {
  // Aravis' fake camera keeps one pending trigger: 5 and 6 reach it within one
  // of its polls, it answers once (exposed after trigger 6). Ids after that
  // stay right — a frame count would be one behind for good.
  ExposureSlotter s = Make();
  for (int64_t n = 0; n < 12; ++n) s.Sent(static_cast<uint64_t>(n), At(n));
  for (int64_t n = 0; n < 12; ++n) {
    if (n == 5) continue;
    const auto id = s.Arrived(At(n, 4), At(n, 12));
    ASSERT_TRUE(id.has_value()) << n << ": " << s.last_reason();
    EXPECT_EQ(*id, static_cast<uint64_t>(n));
  }
  EXPECT_EQ(s.counters().lost, 1u);
  EXPECT_EQ(s.counters().assigned, 11u);
}

TEST(ExposureSlots, AViewExposedTooLongAfterItsInstantIsLateNotTheNextId) {
  ExposureSlotter s = Make();
  s.Sent(0, At(0));
  s.Sent(1, At(1));
  // Trigger 0 reached the camera 20 ms late (0.5 period): it shows neither
  // instant well. Dropped as late; trigger 1's frame is still id 1.
  EXPECT_FALSE(s.Arrived(At(0, 20), At(0, 25)).has_value());
  EXPECT_EQ(s.counters().late, 1u);
  const auto id = s.Arrived(At(1, 2), At(1, 8));
  ASSERT_TRUE(id.has_value()) << s.last_reason();
  EXPECT_EQ(*id, 1u);
  // Just inside the tolerance (0.35 · 40 ms = 14 ms): kept.
  s.Sent(2, At(2));
  EXPECT_EQ(s.Arrived(At(2, 13), At(2, 20)).value_or(99), 2u);
}

TEST(ExposureSlots, AFrameExposedWithoutOurTriggerHasNoId) {
  ExposureSlotter s = Make();
  s.Sent(0, At(0));
  EXPECT_EQ(s.Arrived(At(0, 1), At(0, 5)).value_or(99), 0u);
  // Instant 1 was never triggered on this camera (its trigger thread was late
  // and did not send): a frame exposed then is another client's or a free run.
  EXPECT_FALSE(s.Arrived(At(1, 1), At(1, 5)).has_value());
  EXPECT_EQ(s.counters().mismatched, 1u);
  // A trigger recorded after the frame arrived cannot have caused it.
  s.Sent(2, At(2, 30));
  EXPECT_FALSE(s.Arrived(At(2, 1), At(2, 5)).has_value());
}

TEST(ExposureSlots, StaleAndRepeatedFramesHaveNoId) {
  ExposureSlotter s = Make();
  for (int64_t n = 0; n < 4; ++n) s.Sent(static_cast<uint64_t>(n), At(n));
  EXPECT_EQ(s.Arrived(At(2, 1), At(2, 5)).value_or(99), 2u);
  EXPECT_FALSE(s.Arrived(At(2, 1), At(2, 6)).has_value());  // the same exposure again
  EXPECT_EQ(s.counters().duplicates, 1u);
  EXPECT_FALSE(s.Arrived(At(1, 1), At(2, 7)).has_value());  // an older one, late in the queue
  EXPECT_EQ(s.counters().mismatched, 1u);
  EXPECT_EQ(s.Arrived(At(3, 1), At(3, 5)).value_or(99), 3u);
}

TEST(ExposureSlots, ACameraWhoseClockIsNotTheRoomsGetsNoIds) {
  ExposureSlotter s = Make();
  for (int64_t n = 0; n < 10; ++n) s.Sent(static_cast<uint64_t>(n), At(n));
  // A camera counting from its power-up: exposures seconds "before" the room.
  EXPECT_FALSE(s.Arrived(12'345 * kMs, At(0, 5)).has_value());
  // PTP in TAI while the hosts run UTC: 37 s after the arrival.
  EXPECT_FALSE(s.Arrived(At(1, 37'000), At(1, 5)).has_value());
  // Far older than the late limit.
  EXPECT_FALSE(s.Arrived(At(2, 1), At(2, 1500)).has_value());
  EXPECT_EQ(s.counters().assigned, 0u);
}

TEST(ExposureSlots, ReopenLosesPendingTriggersAndIdsOnlyGoForward) {
  ExposureSlotter s = Make();
  for (int64_t n = 0; n < 3; ++n) s.Sent(static_cast<uint64_t>(n), At(n));
  EXPECT_EQ(s.Arrived(At(0, 1), At(0, 5)).value_or(99), 0u);
  s.Reset();
  EXPECT_EQ(s.pending(), 0u);
  EXPECT_EQ(s.counters().lost, 2u);
  // A frame of the old session comes in late: trigger 1 is forgotten.
  EXPECT_FALSE(s.Arrived(At(1, 1), At(3, 1)).has_value());
  for (int64_t n = 10; n < 13; ++n) s.Sent(static_cast<uint64_t>(n), At(n));
  EXPECT_EQ(s.Arrived(At(10, 2), At(10, 6)).value_or(99), 10u);
  EXPECT_EQ(s.ExpireOlderThan(At(12, 1100), 1000 * kMs), 2u);
  EXPECT_EQ(s.pending(), 0u);
}

// Random faults online: trigger writes delayed by a loaded host, cameras that
// ignore triggers while busy or fold two, frames lost on the wire, receive
// queues that reorder nothing but delay anything. The id handed out is always
// the instant of the exposure; views within the tolerance are kept.
TEST(ExposureSlots, RandomFaultsGiveTheRightIdOrNone) {
  std::mt19937_64 rng(20261215);
  std::uniform_real_distribution<double> u(0, 1);
  ExposureSlotter s = Make();
  int wrong = 0, given = 0, exposed_in_tolerance = 0;
  int64_t busy_until = 0;
  for (int64_t n = 0; n < 5000; ++n) {
    const int64_t write = At(n) + static_cast<int64_t>(u(rng) < 0.1 ? u(rng) * 30 * kMs : u(rng) * 2 * kMs);
    s.Sent(static_cast<uint64_t>(n), At(n) + (write - At(n)) / 2);
    if (write < busy_until || u(rng) < 0.05) continue;  // ignored while busy, or folded into the next
    const int64_t exposure = write + static_cast<int64_t>(u(rng) * 5 * kMs);  // device poll
    busy_until = exposure + static_cast<int64_t>(u(rng) * 50 * kMs);
    if (u(rng) < 0.03) continue;  // lost on the wire
    const int64_t arrival = exposure + 2 * kMs + static_cast<int64_t>(u(rng) * 200 * kMs);
    const int64_t truth = (exposure - kEpoch + 2 * kMs) / kPeriod;
    exposed_in_tolerance += exposure - At(truth) <= 14 * kMs;
    const auto id = s.Arrived(exposure, arrival);
    if (!id) continue;
    ++given;
    if (*id != static_cast<uint64_t>(truth) || exposure - At(truth) > 14 * kMs) ++wrong;
  }
  EXPECT_EQ(wrong, 0);
  // Every view exposed within the tolerance of a triggered instant is kept.
  EXPECT_EQ(given, exposed_in_tolerance);
  EXPECT_GT(given, 3000);
}

// camera_clock: room for the simulated room (its cameras stamp this host's
// clock), own for a real room unless it says otherwise.
TEST(CaptureOptions, CameraClockIsRoomForTheSimulatedRoomAndOwnOtherwise) {
  auto sim_room = ParseStudioConfig(DefaultStudioYaml(), "default");
  ASSERT_TRUE(sim_room.ok()) << sim_room.status().ToString();
  sim_room->capture = YAML::Node(YAML::NodeType::Map);
  auto o = CaptureOptions::FromConfig(*sim_room);
  ASSERT_TRUE(o.ok()) << o.status().ToString();
  EXPECT_EQ(o->camera_clock, CameraClock::kRoom);
  sim_room->capture["camera_clock"] = "own";
  o = CaptureOptions::FromConfig(*sim_room);
  ASSERT_TRUE(o.ok()) << o.status().ToString();
  EXPECT_EQ(o->camera_clock, CameraClock::kOwn);

  YAML::Node root = YAML::Load(DefaultStudioYaml());
  root.remove("sim");
  root.remove("capture");
  YAML::Emitter e;
  e << root;
  auto parsed = ParseStudioConfig(e.c_str(), "real room");
  ASSERT_TRUE(parsed.ok()) << parsed.status().ToString();
  StudioConfig real = *parsed;
  real.capture = YAML::Node(YAML::NodeType::Map);
  o = CaptureOptions::FromConfig(real);
  ASSERT_TRUE(o.ok()) << o.status().ToString();
  EXPECT_EQ(o->camera_clock, CameraClock::kOwn);
  real.capture["camera_clock"] = "room";
  o = CaptureOptions::FromConfig(real);
  ASSERT_TRUE(o.ok()) << o.status().ToString();
  EXPECT_EQ(o->camera_clock, CameraClock::kRoom);
  real.capture["camera_clock"] = "ptp";
  EXPECT_FALSE(CaptureOptions::FromConfig(real).ok());
  real.capture["camera_clock"] = "room";
  real.capture["exposure_tolerance"] = 0.6;
  EXPECT_FALSE(CaptureOptions::FromConfig(real).ok());
}

}  // namespace
}  // namespace hullcast::capture
