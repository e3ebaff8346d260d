// Frame-id assignment without hardware (capture/sync.h): GVSP block id deltas,
// the per-camera trigger ledger (lost frames, failed triggers, stray frames,
// reopen), and timestamp slots for Line0 / free run.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <optional>
#include <queue>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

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

// ---------------------------------------------------------------------------
// A room in a test: triggers a period apart, one camera answering them (or
// not), the frames reaching the host. Every frame knows the trigger it truly
// answered (the instant its exposure started at, to the nearest trigger), so a
// run checks the one rule: an id handed out is that trigger's, or there is none.

constexpr int64_t kMs = 1'000'000;
constexpr int64_t kPeriod = 40 * kMs;  // 25 Hz

struct RoomFrame {
  uint64_t block = 0;
  int64_t exposure = 0;  // host clock
  int64_t arrival = 0;   // host clock; < 0: lost on the wire
  uint64_t truth = 0;
};

struct Event {
  int64_t at;
  int order;  // ties: Sent before Ack / Unsend before Arrived before Reset
  enum Kind { kSent, kAck, kUnsend, kArrive, kReset } kind;
  uint64_t trigger = 0;
  RoomFrame frame;
};

struct RoomResult {
  uint64_t frames = 0, assigned = 0, wrong = 0;
};

class Room {
 public:
  explicit Room(uint64_t first_block = 65500, int64_t camera_clock_offset = 7'000'000'123LL)
      : block_(first_block), offset_(camera_clock_offset) {}

  int64_t Instant(uint64_t n) const { return static_cast<int64_t>(n) * kPeriod; }
  // Trigger n's write starts `write_delay` after its instant; the camera gets
  // it `receipt_delay` later and acks 0.1 ms after that. `write_fails`: the
  // write reports an error `fail_after` after it started (Unsend; whether the
  // camera got it is up to the test: it may Answer all the same).
  void Trigger(uint64_t n, int64_t write_delay = 100'000, bool write_fails = false, int64_t fail_after = 5 * kMs,
               int64_t receipt_delay = 200'000) {
    const int64_t sent = Instant(n) + write_delay;
    events_.push_back({sent, 0, Event::kSent, n, {}});
    received_[n] = sent + receipt_delay;
    if (write_fails) events_.push_back({sent + fail_after, 1, Event::kUnsend, n, {}});
    else events_.push_back({sent + receipt_delay + 100'000, 1, Event::kAck, n, {}});
  }
  // The camera exposes at `exposure` (host clock) and the frame arrives
  // `transfer` later (< 0: lost on the wire; its block id is used all the same).
  void Frame(int64_t exposure, int64_t transfer, std::optional<uint64_t> truth = std::nullopt) {
    RoomFrame f;
    f.block = block_;
    block_ = block_ == 65535 ? 1 : block_ + 1;
    f.exposure = exposure;
    // One stream: frames reach the host in the order they were sent (a
    // starved receiver delays the ones behind too).
    f.arrival = transfer < 0 ? -1 : std::max(exposure + transfer, last_arrival_);
    if (f.arrival >= 0) last_arrival_ = f.arrival;
    // The trigger whose instant the exposure is nearest to (a camera that
    // exposed late shows a later instant).
    f.truth = truth.value_or(static_cast<uint64_t>(std::max<int64_t>(0, (exposure + kPeriod / 2) / kPeriod)));
    if (f.arrival >= 0) events_.push_back({f.arrival, 2, Event::kArrive, 0, f});
  }
  // The usual answer to trigger n: the camera stamps its exposure 0.1 ms after
  // it got the trigger; the frame reaches the host `transfer` later.
  void Answer(uint64_t n, int64_t transfer = 4 * kMs) { Frame(received_.at(n) + 100'000, transfer, n); }
  int64_t Received(uint64_t n) const { return received_.at(n); }
  void ResetAt(int64_t at) { events_.push_back({at, 3, Event::kReset, 0, {}}); }
  void RestartBlocks(uint64_t block) { block_ = block; }
  void SetClockOffset(int64_t offset) { offset_ = offset; }

  // Plays the events in time order into `ledger`.
  RoomResult Run(TriggerLedger& ledger, bool timestamps = true) {
    std::stable_sort(events_.begin(), events_.end(),
                     [](const Event& a, const Event& b) { return a.at != b.at ? a.at < b.at : a.order < b.order; });
    RoomResult r;
    for (const Event& e : events_) {
      switch (e.kind) {
        case Event::kSent: ledger.Sent(e.trigger, e.at, Instant(e.trigger)); break;
        case Event::kAck: ledger.Acked(e.trigger, e.at); break;
        case Event::kUnsend: ledger.Unsend(e.trigger); break;
        case Event::kReset: ledger.Reset(); break;
        case Event::kArrive: {
          ++r.frames;
          std::optional<int64_t> ts;
          if (timestamps) ts = e.frame.exposure + offset_;
          auto id = ledger.Arrived(e.frame.block, e.at, ts);
          ledger.ExpireOlderThan(e.at, ledger.options().late_ns);
          if (!id) break;
          ++r.assigned;
          if (*id != e.frame.truth) {
            ++r.wrong;
            ADD_FAILURE() << "frame exposed at " << e.frame.exposure / 1e6 << " ms (block " << e.frame.block
                          << ") answered trigger " << e.frame.truth << " but got id " << *id;
          }
          break;
        }
      }
    }
    events_.clear();
    return r;
  }

 private:
  uint64_t block_;
  int64_t offset_;
  int64_t last_arrival_ = 0;
  std::map<uint64_t, int64_t> received_;
  std::vector<Event> events_;
};

TEST(TriggerLedger, EachFrameTakesItsTriggersIdAcrossTheBlockWrap) {
  TriggerLedger l;
  Room room(65530);  // near the wrap, as Aravis' fake camera starts
  for (uint64_t n = 0; n < 40; ++n) {
    room.Trigger(n);
    room.Answer(n);
  }
  const RoomResult r = room.Run(l);
  EXPECT_EQ(r.wrong, 0u);
  // The first frame anchors the count and the second completes what is learnt
  // of the camera's clock (kLockstepFrames); neither is published, every
  // other frame is.
  EXPECT_EQ(r.assigned, 38u);
  EXPECT_EQ(l.counters().mismatched, 2u);
  EXPECT_EQ(l.counters().lost, 0u);
  ASSERT_TRUE(l.exposure_offset_ns().has_value());
  EXPECT_NEAR(static_cast<double>(*l.exposure_offset_ns()), 7'000'000'123.0 + 0.3e6, 1e3);  // offset + trigger latency
}

// Frames lost on the wire still advance the block id: the next frame skips the
// lost triggers (counted) and keeps its own id.
TEST(TriggerLedger, LostFramesDoNotShiftLaterIds) {
  TriggerLedger l;
  Room room;
  for (uint64_t n = 0; n < 30; ++n) {
    room.Trigger(n);
    if (n == 10 || n == 11 || n == 20) room.Frame(n * kPeriod + kMs, -1);  // lost on the wire
    else room.Answer(n);
  }
  const RoomResult r = room.Run(l);
  EXPECT_EQ(r.wrong, 0u);
  EXPECT_EQ(r.assigned, 25u);  // 30 − 3 lost − the anchor − the second (learning) frame
  EXPECT_EQ(l.counters().lost, 3u);
  EXPECT_EQ(l.counters().mismatched, 2u);
}

// Aravis' fake camera, starved, folds two triggers into one frame: the register
// was set twice before its poll looked, and it exposes once, after the second.
// The count says the frame answers the first; its timestamp says the second.
TEST(TriggerLedger, FoldedTriggersGiveTheRightIdOrNone) {
  TriggerLedger l;
  Room room;
  for (uint64_t n = 0; n < 60; ++n) {
    room.Trigger(n);
    if (n == 20) continue;                      // folded into 21's frame
    if (n == 21) room.Frame(room.Instant(21) + 3 * kMs, 4 * kMs);  // exposed after trigger 21
    else room.Answer(n);
  }
  const RoomResult r = room.Run(l);
  EXPECT_EQ(r.wrong, 0u);
  // The fold's frame fits no write (Aravis' fake camera exposes at its next
  // trigger poll, after the ack) and is dropped, the next one re-anchors;
  // everything after is published: 60 − trigger 20 − the first two − those two.
  EXPECT_GE(r.assigned, 55u);
  EXPECT_GE(l.counters().mismatched, 2u);
  EXPECT_GE(l.counters().lost, 1u);  // trigger 20 had no frame of its own
}

// A starved camera exposes trigger n so late that it is nearer instant n + 1,
// folding n + 1 in: that view is no one's (never published as n), and the
// following ones are right.
TEST(TriggerLedger, ALateFoldedExposureIsNotPublishedUnderTheEarlierId) {
  TriggerLedger l;
  Room room;
  for (uint64_t n = 0; n < 60; ++n) {
    room.Trigger(n);
    if (n == 31) continue;
    if (n == 30) room.Frame(room.Instant(30) + 21 * kMs, 4 * kMs);  // 21 ms late: ambiguous at best
    else room.Answer(n);
  }
  const RoomResult r = room.Run(l);
  EXPECT_EQ(r.wrong, 0u);
  EXPECT_GE(r.assigned, 55u);
}

// A real camera busy with the previous frame ignores a trigger: no frame, no
// block id. The count shifts by one from there; the time check catches it.
TEST(TriggerLedger, AMissedTriggerFollowedByNormalFramesNeverShiftsIds) {
  TriggerLedger l;
  Room room;
  for (uint64_t n = 0; n < 80; ++n) {
    room.Trigger(n);
    if (n == 25 || n == 50 || n == 51) continue;  // ignored while busy
    room.Answer(n);
  }
  const RoomResult r = room.Run(l);
  EXPECT_EQ(r.wrong, 0u);
  EXPECT_GE(r.assigned, 80u - 3 - 2 - 2);  // the missed, the first two, one re-anchor each time
  // Without timestamps the arrival times alone catch it too (latency floor).
  TriggerLedger l2;
  Room room2;
  for (uint64_t n = 0; n < 80; ++n) {
    room2.Trigger(n);
    if (n == 25 || n == 50 || n == 51) continue;
    room2.Answer(n);
  }
  const RoomResult r2 = room2.Run(l2, /*timestamps=*/false);
  EXPECT_EQ(r2.wrong, 0u);
  EXPECT_GE(r2.assigned, 70u);
}

// The capture_sim failure: a camera silent for 1.6 s (its writes failing, the
// daemon reopening it) whose frame count went on across the reopen. After the
// reopen the count anchor came from the room and the camera's own count did
// not match it: every later view one id too high. Here the camera (block ids
// and clock continue; the writes during the outage fail) comes back and must
// give right ids or none.
TEST(TriggerLedger, LongOutageThenRecovery) {
  for (bool reopen : {false, true}) {
    SCOPED_TRACE(reopen ? "daemon reopened the camera" : "same session");
    TriggerLedger l;
    Room room;
    for (uint64_t n = 0; n < 200; ++n) {
      const bool away = n >= 15 && n < 55;
      room.Trigger(n, 100'000, /*write_fails=*/away, /*fail_after=*/away ? 600 * kMs : 0);
      if (!away && n != 56) room.Answer(n);
      // The camera answered a trigger before it went away, late, after the
      // daemon counted it failed (the ack was lost): a frame no one expects.
      if (n == 14) room.Frame(room.Instant(14) + 30 * kMs, 2 * kMs, 15);
    }
    if (reopen) room.ResetAt(room.Instant(54) + 20 * kMs);
    const RoomResult r = room.Run(l);
    EXPECT_EQ(r.wrong, 0u);
    EXPECT_GE(r.assigned, 200u - 40 - 8);
  }
}

// Jittery latency: writes 0–8 ms late, reaching the camera 0–6 ms after they
// start (a device thread that is not always scheduled at once; together
// within the ledger's exposure tolerance — a view exposed later is dropped,
// see ALateFoldedExposure…), now and then a trigger
// ignored or a frame lost on the wire; the transfer 1–40 ms with a tail to
// 300 ms (a loaded receiver). Never a wrong id, and most views kept. Without
// camera timestamps the arrival is the only evidence, and it cannot tell a
// late frame from the next trigger's once the transfer varies by about a
// period: that variant runs with 1–15 ms transfers and no tail (the limit of
// a camera without timestamps, sync.h).
TEST(TriggerLedger, JitteryLatencyGivesRightIdsOrNone) {
  for (bool timestamps : {true, false}) {
    SCOPED_TRACE(timestamps ? "with camera timestamps" : "arrival times only");
    std::mt19937 rng(7);
    std::uniform_int_distribution<int64_t> expo(0, 6 * kMs), transfer(1 * kMs, (timestamps ? 40 : 15) * kMs),
        write(0, 8 * kMs);
    std::bernoulli_distribution tail(timestamps ? 0.03 : 0.0), ignore(0.02), lose(0.02);
    TriggerLedger l;
    Room room(65000);
    for (uint64_t n = 0; n < 3000; ++n) {
      room.Trigger(n, write(rng), false, 0, 50'000 + expo(rng));
      if (ignore(rng)) continue;
      const int64_t t = tail(rng) ? 300 * kMs : transfer(rng);
      if (lose(rng)) room.Frame(room.Instant(n) + kMs, -1);
      else room.Answer(n, t);
    }
    const RoomResult r = room.Run(l, timestamps);
    EXPECT_EQ(r.wrong, 0u);
    EXPECT_GE(r.assigned, timestamps ? 2600u : 2000u) << "of " << r.frames << " frames";
  }
}

// Whatever happens — folds, ignored triggers, failed writes that reached the
// camera anyway, starved exposures, writes that reached the camera late, frames
// lost on the wire, reopens of a rebooted camera, a transfer that may exceed a
// period — an id handed out is
// the trigger the frame answered. Played online, as the daemon does it: while
// the ledger wants lockstep, a tick whose predecessor is unanswered is not sent.
TEST(TriggerLedger, RandomFaultsNeverGiveAWrongId) {
  std::mt19937 rng(2026);
  std::uniform_int_distribution<int> fault(0, 99);
  std::uniform_int_distribution<int64_t> jitter(0, 5 * kMs), transfer(1 * kMs, 60 * kMs);
  TriggerLedger l;
  struct Due {
    int64_t at;
    int kind;  // 0 unsend, 1 arrival, 2 ack
    uint64_t trigger, block, truth;
    int64_t exposure;
    bool operator>(const Due& o) const { return at > o.at; }
  };
  std::priority_queue<Due, std::vector<Due>, std::greater<Due>> due;
  std::map<std::string, int> reasons;
  uint64_t block = 65400, assigned = 0, wrong = 0, answered = 0, frames = 0;
  int64_t clock_offset = 5'000'000'000LL, last_arrival = 0;
  auto deliver_until = [&](int64_t t) {
    while (!due.empty() && due.top().at <= t) {
      const Due d = due.top();
      due.pop();
      if (d.kind == 0) {
        l.Unsend(d.trigger);
        continue;
      }
      if (d.kind == 2) {
        l.Acked(d.trigger, d.at);
        continue;
      }
      ++frames;
      auto id = l.Arrived(d.block, d.at, d.exposure + clock_offset);
      l.ExpireOlderThan(d.at, l.options().late_ns);
      if (!id) {
        ++reasons[l.last_reason()];
        continue;
      }
      ++assigned;
      if (*id != d.truth) {
        ++wrong;
        ADD_FAILURE() << "frame of trigger " << d.truth << " got id " << *id;
      }
    }
  };
  auto frame = [&](int64_t exposure, int64_t transfer_ns, bool lost) {
    const uint64_t b = block;
    block = block == 65535 ? 1 : block + 1;
    if (lost) return;
    const int64_t at = std::max(exposure + transfer_ns, last_arrival);
    last_arrival = at;
    const uint64_t truth = static_cast<uint64_t>((exposure + kPeriod / 2) / kPeriod);
    due.push({at, 1, 0, b, truth, exposure});
  };
  for (uint64_t n = 0; n < 5000; ++n) {
    const int64_t instant = static_cast<int64_t>(n) * kPeriod, sent = instant + jitter(rng);
    deliver_until(sent);
    l.ExpireOlderThan(sent, l.options().late_ns);  // the daemon does it on every grab, frame or timeout
    if (l.WantsLockstep() && l.pending() > 0) continue;
    const int f = fault(rng);
    if (f == 6) {
      // Reopened: a rebooted camera, new block ids and clock; frames in flight
      // from before arrive after the reopen (stale).
      l.Reset();
      block = 1 + static_cast<uint64_t>(fault(rng));
      clock_offset += static_cast<int64_t>(fault(rng)) * 1'000'000'007LL;
    }
    l.Sent(n, sent, instant);
    const bool fails = f == 0 || f == 1;
    if (fails) due.push({sent + 3 * kMs, 0, n, 0, 0, 0});
    // When the camera got it: a little after the write started, or — the
    // writing thread lost the CPU inside the write — 15–20 ms (f == 4) or
    // 22–32 ms (f == 7) after the instant, nearer the next one.
    const int64_t got = f == 4 ? instant + 15 * kMs + jitter(rng)
                        : f == 7 ? instant + 22 * kMs + 2 * jitter(rng)
                                 : sent + 50'000 + jitter(rng);
    if (!fails) due.push({got + 100'000, 2, n, 0, 0, 0});  // the ack
    if (f == 0 || f == 2 || f == 3) continue;              // failed (never seen) / ignored / folded into the next
    frame(got + 100'000, transfer(rng), f == 5);           // f == 5: lost on the wire
    if (f != 4 && f != 7) ++answered;
  }
  deliver_until(INT64_MAX);
  EXPECT_EQ(wrong, 0u);
  for (const auto& [why, n] : reasons) std::printf("  %5d frames without id: %s\n", n, why.c_str());
  // Lockstep after each of the ~50 reopens costs up to the late limit (25
  // ticks) per unanswered probe: about a third of the ticks carry a trigger.
  EXPECT_GE(answered, 1500u);
  EXPECT_GE(assigned, answered * 6 / 10) << "of " << frames << " frames";
  std::printf("random faults: %llu of %llu answered triggers published, %llu wrong\n",
              static_cast<unsigned long long>(assigned), static_cast<unsigned long long>(answered),
              static_cast<unsigned long long>(wrong));
}

TEST(TriggerLedger, StrayAndBackwardFramesAreMismatchesNeverIds) {
  TriggerLedger l;
  // A frame nobody triggered (free-running camera, another client).
  EXPECT_FALSE(l.Arrived(7, 10 * kMs, 5 * kMs).has_value());
  EXPECT_EQ(l.counters().mismatched, 1u);
  for (uint64_t n = 0; n < 5; ++n) {
    l.Sent(n, 100 * kMs + n * kPeriod);
    auto id = l.Arrived(8 + n, 103 * kMs + n * kPeriod, 101 * kMs + n * kPeriod);
    if (n >= 2) {  // the anchor and the learning frame are not published
      EXPECT_EQ(id, std::optional<uint64_t>(n));
    }
  }
  // Repeated block id: not published.
  l.Sent(5, 100 * kMs + 5 * kPeriod);
  EXPECT_FALSE(l.Arrived(12, 103 * kMs + 5 * kPeriod, 101 * kMs + 5 * kPeriod).has_value());
  // Block id jumps past every trigger sent: no trustworthy id.
  l.Sent(6, 100 * kMs + 6 * kPeriod);
  EXPECT_FALSE(l.Arrived(40, 103 * kMs + 6 * kPeriod, 101 * kMs + 6 * kPeriod).has_value());
  EXPECT_GE(l.counters().mismatched, 3u);
}

TEST(TriggerLedger, ResetAfterReopenCountsPendingAsLost) {
  TriggerLedger l;
  l.Sent(0, 0);
  l.Sent(1, kPeriod);
  l.Reset();  // camera rebooted: ids restart, both frames are gone
  EXPECT_EQ(l.counters().lost, 2u);
  EXPECT_EQ(l.pending(), 0u);
}

TEST(TriggerLedger, BoundedAndExpiring) {
  LedgerOptions o;
  o.capacity = 4;
  ASSERT_TRUE(o.Validate().ok());
  TriggerLedger l(o);
  for (uint64_t n = 0; n < 10; ++n) l.Sent(n, static_cast<int64_t>(n));
  EXPECT_EQ(l.pending(), 4u);
  EXPECT_EQ(l.counters().lost, 6u);
  EXPECT_EQ(l.ExpireOlderThan(9, 1), 2u);  // sent at 6 and 7
  EXPECT_EQ(l.pending(), 2u);
  LedgerOptions bad;
  bad.exposure_tolerance = 0.5;
  EXPECT_FALSE(bad.Validate().ok());
}

// Random drops on the wire: whatever the camera loses, every id handed out is
// the trigger the frame answered, and assigned + lost + mismatched = triggers.
TEST(TriggerLedger, RandomDropsNeverGiveAWrongId) {
  std::mt19937 rng(42);
  std::bernoulli_distribution drop(0.2);
  LedgerOptions o;
  o.capacity = 1000;
  TriggerLedger l(o);
  Room room(65000);
  for (uint64_t n = 0; n < 2000; ++n) {
    room.Trigger(n);
    if (drop(rng)) room.Frame(room.Instant(n) + kMs, -1);
    else room.Answer(n);
  }
  const RoomResult r = room.Run(l);
  EXPECT_EQ(r.wrong, 0u);
  EXPECT_EQ(r.assigned + 2, r.frames);
  EXPECT_EQ(l.counters().assigned + l.counters().lost + l.counters().mismatched + l.pending(), 2000u);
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
