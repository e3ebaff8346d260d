// Frame ids across cameras (issue 5, DESIGN.md §1): every view of one instant
// carries the same frame id, on every camera of every host, so the recon
// assembler can group them; a view whose id is uncertain is dropped and counted,
// never published under a wrong id.
//
// Software trigger. The daemon fires trigger n (the room's trigger count, at the
// room instant t_n) on every camera. Two kinds of evidence say which trigger a
// frame answered, and a frame gets an id only when both agree:
//  - Counting. The GVSP block id advances by one per frame the camera produced,
//    including frames lost on the wire, so a frame whose block id advanced by d
//    answers the d-th trigger sent after the previous frame's — *if* the camera
//    answered every trigger. A real GigE camera ignores a trigger that arrives
//    while it is still busy, and Aravis' fake camera folds two triggers that
//    arrive within one of its trigger polls into one frame; after that the
//    count alone is shifted for good (the capture_sim failure of 2026-12-15:
//    260 views one id too high after a starved camera came back).
//  - Time. A frame cannot answer a trigger sent after it arrived, nor one sent
//    far longer ago than the camera's usual trigger→arrival latency; and its
//    GVSP timestamp (the camera's clock at exposure) minus the time the
//    trigger's write started is the same for every frame of a camera (clock
//    offset + the camera's trigger latency), up to that latency's jitter.
//    Aravis' fake camera has no GevTimestampControlLatch / TimestampLatch to
//    map its clock onto the host's, and a camera without PTP has its own
//    clock, so the offset (camera clock − host clock) is learnt, as an
//    interval: a matched frame's trigger reached the camera after its write
//    started and before the write ended (its ack, the next write's start, the
//    frame's arrival), so offset ∈ [ts − end, ts − start]; the intersection
//    over the recent frames is the offset (NTP's reasoning, the write as the
//    round trip). ts minus that interval is when the camera got the trigger,
//    on the host clock, and one camera's writes follow each other, so it
//    overlaps one write at most (pending, or recently retired: then the frame
//    is stale), however late the writing thread ran. A write that reached the
//    camera more than exposure_tolerance periods after the trigger's instant
//    (the writing thread lost the CPU on a loaded host) exposed nearer another
//    instant than the other cameras' views of that id: dropped as late.
// When the count and the time disagree (a stale frame of an earlier session, a
// trigger write that failed on the host but reached the camera, a folded or
// missed trigger) the frame is dropped (mismatched) and the ledger re-anchors
// on it by time alone: the next frame must then agree with that anchor before
// it is published. One disagreement is not one: a time that names a *later*
// trigger than the count is what a camera that missed triggers gives (the
// count only says "at least the d-th") — but also what a camera whose
// timestamps lag its triggers by a varying amount gives (Aravis' fake camera
// stamps at its trigger poll; a camera that queues a trigger while busy
// exposes late). So that frame is published only for a camera whose offset
// has been one narrow interval (≤ 2 ms) over the last 8 or more frames; a
// starved camera that ignores every other trigger then still delivers what it
// exposes.
// A session's first anchor needs the frame's arrival to be unambiguous: the
// one trigger in flight, or, once the camera's least trigger→arrival latency
// is known, one trigger whose latency lies less than a period (minus the
// tolerance) above it. Since the latency may exceed a period, until the ledger
// has its anchor and three offset samples the daemon keeps one trigger in
// flight (WantsLockstep). Neither the anchoring frame nor the second
// (offset-learning) frame is published. Without camera timestamps (arrival
// times only) ids stay right only while the trigger→arrival latency varies by
// less than about half a period.
// Lost views: triggers passed over by an assigned frame (block id gaps, a
// missed trigger), triggers whose frame never came within the late limit, and
// the ones pending when the camera is reopened.
//
// Hardware trigger (Line0) and free run. No per-trigger bookkeeping is possible
// on the host (the pulse count lives in the sync generator), so the id is the
// timestamp slot of a clock shared by the room — PTP camera timestamps when
// the cameras run IEEE 1588, the hosts' NTP/PTP wall clock otherwise:
// id = round((t − epoch) / period). A frame farther than `tolerance` periods from
// a slot centre is ambiguous and dropped, as is a second frame in a slot.
#pragma once

#include <cstdint>
#include <deque>
#include <optional>
#include <utility>

#include "core/status.h"

namespace hullcast::capture {

// GVSP 16-bit block ids count 1..65535 and skip 0 on wrap. Frames produced from
// `previous` to `current` (1 = the next frame); 0 when equal; block ids going
// backwards by less than half the range give a negative delta.
int64_t GvspBlockDelta(uint64_t previous, uint64_t current);

struct SyncCounters {
  uint64_t assigned = 0;     // frames given an id
  uint64_t lost = 0;         // triggers whose frame never arrived (block id gaps, timeouts)
  uint64_t mismatched = 0;   // frames with no matching trigger / out of order / ambiguous slot
  uint64_t late = 0;         // frames that arrived after the late limit
  uint64_t duplicates = 0;   // a second frame in the same slot (timestamp matching)
};

// Per camera, software trigger.
struct LedgerOptions {
  double period_ns = 4e7;           // trigger period (1 / room rate)
  // Fraction of a period. A view whose trigger reached the camera more than
  // this after the trigger's instant (a loaded host: the writing thread lost
  // the CPU) is dropped as late: it shows another moment than the other
  // cameras' views of that id, nearer the next instant past half a period.
  // 0.35 (14 ms at 25 Hz) leaves room for the learnt clock offset's error.
  // The daemon does not start a write later than this after its tick.
  double exposure_tolerance = 0.35;
  // A frame arriving later than this after its trigger is dropped (late): its
  // trigger is retired (the id is known, the view too old to be useful).
  int64_t late_ns = 1'000'000'000;
  size_t capacity = 256;            // pending triggers kept (oldest counted lost)
  size_t window = 32;               // frames the learnt minima are taken over
  Status Validate() const;
};

// What the host knows of one received frame.
struct FrameArrival {
  uint64_t block_id = 0;                 // GVSP block id
  int64_t arrival_ns = 0;                // host monotonic clock when it arrived
  std::optional<int64_t> camera_ns;      // GVSP timestamp (camera clock), when the camera gives one
};

class TriggerLedger {
 public:
  explicit TriggerLedger(LedgerOptions options = {}) : options_(options) {}

  // Trigger `frame_id` of the room (its nominal instant `instant_ns`) went to the
  // camera; the write started at `sent_ns` (host monotonic). Record it before
  // the write: the frame may arrive before the write returns.
  void Sent(uint64_t frame_id, int64_t sent_ns, std::optional<int64_t> instant_ns = std::nullopt);
  // The camera acknowledged the write of `frame_id` at `ack_ns`: it got the
  // trigger between sent_ns and then. One camera's writes follow each other,
  // so these intervals never overlap: a frame whose timestamp (on the host
  // clock) falls in one names its trigger exactly, however late the writing
  // thread was scheduled.
  void Acked(uint64_t frame_id, int64_t ack_ns);
  // The trigger `frame_id` did not go out after all (its GVCP write failed).
  // The camera may have got it nevertheless (the ack was lost), so the count
  // is no longer certain: the ledger re-anchors by time, and a frame that
  // fits this trigger is dropped.
  void Unsend(uint64_t frame_id);
  // A frame arrived: its room id, or nullopt when it has none (counted as
  // mismatched, or late).
  std::optional<uint64_t> Arrived(const FrameArrival& frame);
  std::optional<uint64_t> Arrived(uint64_t block_id, int64_t arrival_ns,
                                  std::optional<int64_t> camera_ns = std::nullopt) {
    return Arrived(FrameArrival{block_id, arrival_ns, camera_ns});
  }
  // Camera reopened: block ids may restart and its clock may have been reset;
  // the pending triggers went to the old session (counted lost). The learnt
  // trigger→arrival latency stays (it belongs to the link and the camera model).
  void Reset();
  // Triggers sent more than `age_ns` before `now_ns` are lost: their frames are
  // not coming (the device's frame retention is shorter). Returns how many.
  uint64_t ExpireOlderThan(int64_t now_ns, int64_t age_ns);

  // True while an id could only come from an ambiguous arrival: no count
  // anchor, or (for a camera that gives timestamps) no learnt clock offset yet.
  // The daemon then fires the next trigger only once the previous one is
  // answered or expired, so exactly one trigger is in flight and the anchor
  // cannot name the wrong one, whatever the camera's latency.
  bool WantsLockstep() const {
    return !last_block_.has_value() || (timestamps_seen_ && offset_samples_.size() < kLockstepFrames);
  }
  size_t pending() const { return pending_.size(); }
  // Why the last Arrived gave no id ("" when it gave one), for logs.
  const char* last_reason() const { return last_reason_; }
  const SyncCounters& counters() const { return counters_; }
  const LedgerOptions& options() const { return options_; }
  // Learnt per camera (nullopt until a frame was matched): the least
  // timestamp − write start (robust: samples far below the median, from a
  // frame matched to the wrong trigger, are left out) and the least
  // arrival − write start over the recent frames.
  std::optional<int64_t> exposure_offset_ns() const;
  std::optional<int64_t> arrival_latency_ns() const;

 private:
  struct Pending {
    uint64_t frame_id;
    uint64_t seq;        // how many triggers went to this session's camera before it
    int64_t sent_ns;
    int64_t instant_ns;
    // Its write failed on the host (Unsend): the camera may have got it all the
    // same (a lost ack). A frame that fits it is dropped, never given another
    // trigger's id; it blocks an anchor by arrival until it expires.
    bool unsent = false;
    int64_t ack_ns = 0;  // 0: not acknowledged (yet)
  };
  // Index into pending_ of the trigger that the time evidence names, or -1.
  int TimeAnchor(const FrameArrival& f) const;
  bool TimeAgrees(size_t i, const FrameArrival& f) const;  // pending_[i] as this frame's trigger
  // The pending trigger whose write overlaps when the camera got this frame's
  // trigger (by its timestamp and the offset interval), if exactly one write
  // does; *stale when that write is a retired trigger's.
  int ByTimestamp(const FrameArrival& f, bool* stale) const;
  int64_t WriteEnd(size_t i, int64_t arrival_ns) const;
  bool OffsetEstablished() const;
  bool OffsetTrusted() const;
  // pending_[i] is this frame's trigger: publish it (or drop it as late).
  std::optional<uint64_t> Match(size_t i, const FrameArrival& f);
  std::optional<std::pair<int64_t, int64_t>> OffsetInterval() const;
  // Retires the pending triggers before index `i` (lost) and `i` itself.
  void RetireThrough(size_t i);
  void Learn(const Pending& p, const FrameArrival& f, int64_t end_ns);
  void Mismatch();

  LedgerOptions options_;
  std::deque<Pending> pending_;
  uint64_t next_seq_ = 0;
  // Count chain: the block id and trigger sequence number of the last frame
  // matched to a trigger (anchored or published).
  std::optional<uint64_t> last_block_;
  uint64_t last_seq_ = 0;
  // Camera clock offset bounds per matched frame: [timestamp − write end,
  // timestamp − write start] (this session's camera clock).
  std::deque<std::pair<int64_t, int64_t>> offset_samples_;
  struct Window {
    int64_t sent, end;  // a retired trigger's write
  };
  std::deque<Window> retired_;
  static constexpr size_t kRetiredKept = 4;
  std::deque<int64_t> latency_samples_;   // arrival − sent
  int unanchored_ = 0;                    // frames in a row that no trigger fitted
  bool timestamps_seen_ = false;
  const char* last_reason_ = "";
  static constexpr int kRelearnAfter = 8;
  static constexpr size_t kLockstepFrames = 3;  // offset samples before triggers go at full rate
  SyncCounters counters_;
};

// Software trigger, cameras whose clock is the room's (CaptureOptions::
// camera_clock = room). GigE Vision 2.0 cameras synchronised by PTP (IEEE 1588)
// to the room's grandmaster stamp every exposure in the room's time base, and
// the simulated cameras stamp this host's clock, which is exactly that. The
// daemon sends trigger n at the room instant epoch + n·period and a camera
// exposes when its trigger reaches it, so the exposure stamp itself names the
// instant: n = floor((t − epoch + early) / period). This holds whatever the
// camera did with its other triggers (one folded into the next — Aravis' fake
// camera keeps one pending trigger —, one ignored while busy, a reopen), which
// is what shifts a count of frames for good (TriggerLedger's problem). A frame
// gets id n only when
//  - it was exposed in [instant − early, instant + tolerance·period]: before the
//    instant only by the clocks' error (a trigger cannot be obeyed before it is
//    sent), and not so long after it that it shows another moment than the
//    other cameras' views of n (a trigger write delayed on a loaded host, a
//    camera that queued the trigger while busy): those are dropped as late;
//  - trigger n was sent to this camera before the frame arrived (a frame
//    exposed without our trigger — another client's, a free-running camera —
//    is dropped as mismatched);
//  - its exposure precedes its arrival (up to `early`) and is at most the late
//    limit older: a camera whose clock is not the room's fails this at once
//    (counted as mismatched; the daemon logs it);
//  - n is newer than the camera's last id (a stale or repeated frame).
// Triggers passed over by an assigned id, unanswered past the late limit, or
// pending when the camera is reopened are lost views.
struct ExposureSlotOptions {
  int64_t epoch_ns = 0;        // room instant of id 0 (the room clock, ns)
  double period_ns = 4e7;      // trigger period (1 / room rate)
  // Fraction of a period an exposure may follow its instant. 0.35 (14 ms at
  // 25 Hz): the other cameras' views of the id were exposed within the same
  // bound, so two views of one id are at most that far apart in time.
  double tolerance = 0.35;
  int64_t early_ns = 2'000'000;  // camera clock error allowed before the instant (PTP: < 1 µs)
  int64_t late_ns = 1'000'000'000;  // exposure → arrival at most this (older frames are late)
  size_t capacity = 256;       // pending triggers kept (oldest counted lost)
  Status Validate() const;
};

class ExposureSlotter {
 public:
  explicit ExposureSlotter(ExposureSlotOptions options = {}) : options_(options) {}
  // The room instant of id 0 (known once the trigger clock runs).
  void SetEpoch(int64_t epoch_ns) { options_.epoch_ns = epoch_ns; }
  // Trigger `frame_id` goes to the camera; `sent_ns` on the room clock, taken
  // before the write (the frame may arrive before the write returns). A write
  // that fails is not taken back: if the camera got it after all, its frame's
  // exposure names its instant just as well.
  void Sent(uint64_t frame_id, int64_t sent_ns);
  // A frame exposed at `exposure_ns` (camera stamp) reached the host at
  // `arrival_ns` (both on the room clock): its id, or nullopt (counted).
  std::optional<uint64_t> Arrived(int64_t exposure_ns, int64_t arrival_ns);
  // Camera reopened: its pending triggers went to the old session (lost). The
  // last id stays: ids only go forward on the room clock.
  void Reset();
  // Triggers sent more than `age_ns` before `now_ns` (room clock) are lost.
  uint64_t ExpireOlderThan(int64_t now_ns, int64_t age_ns);

  size_t pending() const { return pending_.size(); }
  const char* last_reason() const { return last_reason_; }
  const SyncCounters& counters() const { return counters_; }
  const ExposureSlotOptions& options() const { return options_; }

 private:
  struct Pending {
    uint64_t frame_id;
    int64_t sent_ns;
  };
  ExposureSlotOptions options_;
  std::deque<Pending> pending_;  // ascending ids
  std::optional<uint64_t> last_id_;
  const char* last_reason_ = "";
  SyncCounters counters_;
};

// Hardware trigger / free run: timestamp slots.
struct SlotOptions {
  int64_t epoch_ns = 0;     // slot 0's centre on the shared clock
  double period_ns = 4e7;   // 1 / room frame rate
  double tolerance = 0.25;  // fraction of a period a frame may sit off the slot centre
  Status Validate() const;
};

class TimestampSlotter {
 public:
  explicit TimestampSlotter(SlotOptions options) : options_(options) {}
  // The id of a frame stamped `t_ns` on the shared clock, or nullopt (counted)
  // when it is off every slot centre by more than the tolerance, or its slot was
  // already taken, or it is older than the newest slot given out.
  std::optional<uint64_t> Assign(int64_t t_ns);
  const SyncCounters& counters() const { return counters_; }

 private:
  SlotOptions options_;
  std::optional<int64_t> last_slot_;
  SyncCounters counters_;
};

}  // namespace hullcast::capture
