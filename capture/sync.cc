#include "capture/sync.h"

#include <algorithm>
#include <cmath>
#include <climits>
#include <iterator>
#include <vector>

namespace hullcast::capture {

int64_t GvspBlockDelta(uint64_t previous, uint64_t current) {
  // Ids live in 1..65535 (0 is never sent), so arithmetic is modulo 65535 on id − 1.
  constexpr int64_t kRange = 65535;
  const int64_t p = static_cast<int64_t>((previous - 1) % kRange);
  const int64_t c = static_cast<int64_t>((current - 1) % kRange);
  int64_t d = ((c - p) % kRange + kRange) % kRange;
  if (d > kRange / 2) d -= kRange;  // went backwards
  return d;
}

Status LedgerOptions::Validate() const {
  if (!(period_ns > 0)) return InvalidArgumentError("ledger: trigger period must be > 0");
  if (!(exposure_tolerance > 0 && exposure_tolerance < 0.5)) {
    return InvalidArgumentError("ledger: exposure_tolerance must be in (0, 0.5)");
  }
  if (late_ns <= 0) return InvalidArgumentError("ledger: late limit must be > 0");
  if (capacity < 1 || window < 1) return InvalidArgumentError("ledger: capacity and window must be >= 1");
  return Status::Ok();
}

namespace {

std::optional<int64_t> MinOf(const std::deque<int64_t>& v) {
  if (v.empty()) return std::nullopt;
  return *std::min_element(v.begin(), v.end());
}

// The arrival latency floor is trusted once it has seen this many frames.
constexpr size_t kMinSamples = 3;
// How far past its write's ack a camera's timestamp may put the trigger's
// receipt: its exposure latency jitters a little (TimeAgrees).
constexpr int64_t kSlackNs = 500'000;
// An offset interval this narrow, consistent over this many frames, means the
// camera stamps its exposures at a fixed latency after its triggers (one whose
// stamps lag by a varying amount contradicts itself within a few frames).
constexpr int64_t kTrustedWidthNs = 2'000'000;
constexpr size_t kTrustedSamples = 8;

}  // namespace

// The camera's clock offset (camera time − host time) as an interval: a
// matched frame's trigger reached the camera after its write started and
// before the write ended (its ack, the next write's start, the frame's
// arrival), so offset ∈ [timestamp − end, timestamp − start]; the intersection
// over the recent frames is the offset (NTP's reasoning, with the write as
// the round trip). Empty when a sample contradicts the others (a frame matched
// to the wrong trigger, a clock that jumped).
std::optional<std::pair<int64_t, int64_t>> TriggerLedger::OffsetInterval() const {
  if (offset_samples_.empty()) return std::nullopt;
  int64_t lo = INT64_MIN, hi = INT64_MAX;
  for (const auto& [l, h] : offset_samples_) {
    lo = std::max(lo, l);
    hi = std::min(hi, h);
  }
  return std::make_pair(lo, hi);
}

std::optional<int64_t> TriggerLedger::exposure_offset_ns() const {
  const auto r = OffsetInterval();
  if (!r || r->first > r->second) return std::nullopt;
  return r->second;
}

void TriggerLedger::Acked(uint64_t frame_id, int64_t ack_ns) {
  for (auto it = pending_.end(); it != pending_.begin();) {
    --it;
    if (it->frame_id == frame_id) {
      it->ack_ns = ack_ns;
      return;
    }
  }
}
// The arrival latency is a floor (minimum): receive jitter only ever adds.
std::optional<int64_t> TriggerLedger::arrival_latency_ns() const {
  return latency_samples_.size() >= kMinSamples ? MinOf(latency_samples_) : std::nullopt;
}

void TriggerLedger::Sent(uint64_t frame_id, int64_t sent_ns, std::optional<int64_t> instant_ns) {
  if (pending_.size() >= options_.capacity) {
    pending_.pop_front();
    ++counters_.lost;
  }
  pending_.push_back({frame_id, next_seq_++, sent_ns, instant_ns.value_or(sent_ns)});
  // Writes follow each other: every earlier write had ended by now.
  for (Window& w : retired_) w.end = std::min(w.end, sent_ns);
}

void TriggerLedger::Unsend(uint64_t frame_id) {
  for (auto it = pending_.end(); it != pending_.begin();) {
    --it;
    if (it->frame_id == frame_id) {
      if (!it->unsent) {
        it->unsent = true;
        // Whether it takes a place in the camera's frame count is unknown.
        last_block_.reset();
      }
      return;
    }
  }
}

int64_t TriggerLedger::WriteEnd(size_t i, int64_t arrival_ns) const {
  // The write ended by its ack, before the next write started (one thread
  // writes them in turn), and before the frame came back.
  int64_t end = arrival_ns;
  if (pending_[i].ack_ns != 0) end = std::min(end, pending_[i].ack_ns + kSlackNs);
  if (i + 1 < pending_.size()) end = std::min(end, pending_[i + 1].sent_ns);
  return end;
}

int TriggerLedger::ByTimestamp(const FrameArrival& f, bool* stale) const {
  *stale = false;
  const auto r = OffsetInterval();
  if (!f.camera_ns || !r || r->first > r->second) return -1;
  // When the camera got this frame's trigger, on the host clock: within
  // [ts − hi, ts − lo]. The trigger is the one whose write that overlaps —
  // exactly one, or the frame has no id.
  const int64_t from = *f.camera_ns - r->second, to = *f.camera_ns - r->first;
  int found = -1, n = 0;
  for (const Window& w : retired_) {
    if (from < w.end && to >= w.sent) ++n;  // an already answered or passed trigger
  }
  const int retired_hits = n;
  for (size_t i = 0; i < pending_.size(); ++i) {
    if (pending_[i].sent_ns > f.arrival_ns) break;  // sent in order
    if (from < WriteEnd(i, f.arrival_ns) && to >= pending_[i].sent_ns - kSlackNs) {
      ++n;
      found = static_cast<int>(i);
    }
  }
  if (n != 1) return -1;
  *stale = retired_hits == 1;
  return *stale ? -1 : found;
}

bool TriggerLedger::TimeAgrees(size_t i, const FrameArrival& f) const {
  const Pending& p = pending_[i];
  // A frame cannot answer a trigger sent after it arrived.
  if (p.sent_ns > f.arrival_ns) return false;
  if (f.camera_ns && exposure_offset_ns()) {
    // The camera's clock offset is known (learnt in lockstep, unambiguously):
    // the timestamp names the trigger. The arrival says no more than the
    // above: a loaded receiver delays frames by anything.
    bool stale = false;
    return ByTimestamp(f, &stale) == static_cast<int>(i);
  }
  const int64_t tol = static_cast<int64_t>(options_.exposure_tolerance * options_.period_ns);
  const int64_t period = static_cast<int64_t>(options_.period_ns);
  const int64_t latency = f.arrival_ns - p.sent_ns;
  // The one trigger in flight (every earlier one answered, passed over or
  // expired; the next not sent before the frame arrived): it is this frame's,
  // however slow the camera or the host (the daemon's lockstep, WantsLockstep).
  const bool alone = i == 0 && (pending_.size() == 1 || pending_[1].sent_ns > f.arrival_ns);
  if (alone) return latency <= options_.late_ns;
  // Arrival alone, several in flight: it must rule out the next older trigger
  // too, whose latency would be one period more, and the next newer one
  // (faster than this camera ever answers: the id would be too high). Until
  // the camera's latency floor is known from a full window of frames, a frame
  // is taken to answer a trigger sent less than a period minus the tolerance
  // before it arrived.
  const auto floor = latency_samples_.size() >= options_.window ? arrival_latency_ns() : std::nullopt;
  if (floor && latency < *floor - tol) return false;
  const int64_t most = floor ? *floor + period - tol : period - tol;
  return latency < most;
}

int TriggerLedger::TimeAnchor(const FrameArrival& f) const {
  if (f.camera_ns && exposure_offset_ns()) {
    bool stale = false;
    return ByTimestamp(f, &stale);
  }
  int found = -1, candidates = 0;
  for (size_t i = 0; i < pending_.size(); ++i) {
    if (pending_[i].sent_ns > f.arrival_ns) break;  // sent in order
    if (!TimeAgrees(i, f)) continue;
    ++candidates;
    found = static_cast<int>(i);
  }
  return candidates == 1 ? found : -1;
}

void TriggerLedger::RetireThrough(size_t i) {
  // Passed over: their frames never came (or were lost on the wire); a failed
  // write is not a lost view.
  for (size_t k = 0; k < i; ++k) counters_.lost += pending_[k].unsent ? 0 : 1;
  // Their writes are remembered a little longer: a late frame that fits one
  // of them must not be taken for a newer trigger's.
  for (size_t k = 0; k <= i; ++k) {
    const int64_t end = pending_[k].ack_ns != 0 ? pending_[k].ack_ns + kSlackNs
                        : k + 1 < pending_.size() ? pending_[k + 1].sent_ns
                                                  : INT64_MAX;
    retired_.push_back({pending_[k].sent_ns - kSlackNs, end});
    while (retired_.size() > kRetiredKept) retired_.pop_front();
  }
  pending_.erase(pending_.begin(), pending_.begin() + static_cast<std::ptrdiff_t>(i) + 1);
}

void TriggerLedger::Learn(const Pending& p, const FrameArrival& f, int64_t end_ns) {
  latency_samples_.push_back(f.arrival_ns - p.sent_ns);
  // The link's latency floor is steadier than the exposure offset: a longer memory.
  while (latency_samples_.size() > 4 * options_.window) latency_samples_.pop_front();
  if (f.camera_ns) {
    offset_samples_.push_back({*f.camera_ns - end_ns, *f.camera_ns - p.sent_ns});
    while (offset_samples_.size() > options_.window) offset_samples_.pop_front();
    const auto r = OffsetInterval();
    if (r && r->first > r->second) {
      // This sample contradicts the others: one of them came from a frame
      // matched to the wrong trigger (or the clock jumped). Start again,
      // from this one.
      offset_samples_.erase(offset_samples_.begin(), offset_samples_.end() - 1);
    }
  }
}

bool TriggerLedger::OffsetEstablished() const {
  const auto r = OffsetInterval();
  return offset_samples_.size() >= kLockstepFrames && r && r->first <= r->second;
}

bool TriggerLedger::OffsetTrusted() const {
  const auto r = OffsetInterval();
  return offset_samples_.size() >= kTrustedSamples && r && r->first <= r->second &&
         r->second - r->first <= kTrustedWidthNs;
}

std::optional<uint64_t> TriggerLedger::Match(size_t i, const FrameArrival& f) {
  const Pending p = pending_[i];
  const int64_t end = WriteEnd(i, f.arrival_ns);
  last_block_ = f.block_id;
  last_seq_ = p.seq;
  // When the camera got the trigger, at the latest: by the end of its write,
  // and by ts − the offset's lower bound. Past the tolerance after the
  // instant, the view shows another moment than the other cameras' views of
  // this id.
  const auto r = OffsetInterval();
  const int64_t tol = static_cast<int64_t>(options_.exposure_tolerance * options_.period_ns);
  int64_t got_by = end;
  if (f.camera_ns && r && r->first <= r->second) got_by = std::min(got_by, *f.camera_ns - r->first);
  const bool off_instant = f.camera_ns && got_by - p.instant_ns > tol;
  // Its trigger is known, late or not: what it says of the camera's clock holds.
  Learn(p, f, end);
  if (off_instant || f.arrival_ns - p.sent_ns > options_.late_ns) {
    // The id is known, but the view was exposed nearer another instant (the
    // write reached the camera late), or is too old to be useful.
    RetireThrough(i);
    ++counters_.late;
    last_reason_ = off_instant ? "late: its trigger reached the camera too long after the instant"
                               : "late: arrived after the late limit";
    return std::nullopt;
  }
  RetireThrough(i);
  if (f.camera_ns && offset_samples_.size() < kLockstepFrames) {
    // Its offset not learnt yet: this camera's exposure instants are not
    // known well enough to publish (lockstep frames only teach).
    ++counters_.mismatched;
    last_reason_ = "learning the camera's clock offset";
    return std::nullopt;
  }
  ++counters_.assigned;
  last_reason_ = "";
  return p.frame_id;
}

std::optional<uint64_t> TriggerLedger::Arrived(const FrameArrival& f) {
  if (f.camera_ns) timestamps_seen_ = true;
  const bool had_chain = last_block_.has_value();
  if (last_block_.has_value()) {
    const int64_t d = GvspBlockDelta(*last_block_, f.block_id);
    if (d <= 0) {
      // Repeated or backwards block id: a stale frame of an earlier session or
      // a rebooted camera. Never an id; re-anchor on a later frame.
      ++counters_.mismatched;
      last_block_.reset();
      last_reason_ = "block id not after the last one (stale frame or rebooted camera)";
      return std::nullopt;
    }
    // The camera produced d frames since the last one matched: this one answers
    // the d-th trigger sent after that one's if the camera answered each, a
    // later one if it missed some (busy, folded), never an earlier one.
    const uint64_t seq = last_seq_ + static_cast<uint64_t>(d);
    if (f.camera_ns && OffsetEstablished()) {
      // The timestamp names the trigger (its write windows are exact), and the
      // count must agree. A later trigger than the count's is what a camera
      // that missed triggers gives (lost views, no doubt about this one) — but
      // also what a camera gives whose timestamps lag its triggers by a
      // varying amount (Aravis' fake camera stamps at its trigger poll; a
      // camera that queues a trigger while busy exposes late). So the time
      // alone is trusted only for a camera whose offset has stayed one narrow
      // interval over a full window of frames.
      bool stale = false;
      const int t = ByTimestamp(f, &stale);
      if (t >= 0 && !pending_[static_cast<size_t>(t)].unsent) {
        const uint64_t st = pending_[static_cast<size_t>(t)].seq;
        if (st == seq || (st > seq && OffsetTrusted())) return Match(static_cast<size_t>(t), f);
      }
    } else {
      for (size_t i = 0; i < pending_.size(); ++i) {
        if (pending_[i].seq != seq) continue;
        if (pending_[i].unsent || !TimeAgrees(i, f)) break;
        return Match(i, f);
      }
    }
    // Count and time disagree (or the count names a trigger not sent, or one
    // forgotten): no trustworthy id. Re-anchor below, on time alone.
  }
  ++counters_.mismatched;
  const int i = TimeAnchor(f);
  if (i < 0) {
    last_block_.reset();
    if (f.camera_ns && exposure_offset_ns() && ++unanchored_ >= kRelearnAfter) {
      // Nothing fits the learnt clock offset for a while: the camera's clock
      // jumped (PTP step, reboot unnoticed). Learn it again from arrivals.
      offset_samples_.clear();
      unanchored_ = 0;
    }
    last_reason_ = had_chain ? "count and time disagree, no trigger fits the time" : "no trigger fits the time";
    return std::nullopt;
  }
  unanchored_ = 0;
  if (pending_[static_cast<size_t>(i)].unsent) {
    // It answers a trigger whose write failed: no anchor on it (its place in
    // the count is unknown), and no one else's id.
    last_block_.reset();
    pending_.erase(pending_.begin() + i);
    last_reason_ = "answers a trigger whose write failed";
    return std::nullopt;
  }
  // This frame anchors the count; it is not published itself: the next frame
  // must agree with it on both counts first. Its timestamp is learnt: in
  // lockstep (one trigger in flight) it is the answer to that trigger; if it
  // was not after all (a stale frame, or one answering a trigger whose write
  // failed on the host but reached the camera), the next frames fit neither
  // the count nor the offset, so they are dropped until it is learnt again.
  const Pending p = pending_[static_cast<size_t>(i)];
  Learn(p, f, WriteEnd(static_cast<size_t>(i), f.arrival_ns));
  last_block_ = f.block_id;
  last_seq_ = p.seq;
  RetireThrough(static_cast<size_t>(i));
  last_reason_ = had_chain ? "count and time disagree: re-anchored on time" : "anchored on time";
  return std::nullopt;
}

void TriggerLedger::Reset() {
  for (const Pending& p : pending_) counters_.lost += p.unsent ? 0 : 1;
  pending_.clear();
  last_block_.reset();
  offset_samples_.clear();  // a reopened (maybe rebooted) camera: a new clock
  retired_.clear();
  unanchored_ = 0;
  timestamps_seen_ = false;
}

uint64_t TriggerLedger::ExpireOlderThan(int64_t now_ns, int64_t age_ns) {
  uint64_t n = 0;
  // Only for triggers the camera certainly never answered (age well beyond
  // its frame retention); the count chain stays (its sequence numbers do not
  // depend on what is pending).
  while (!pending_.empty() && now_ns - pending_.front().sent_ns > age_ns) {
    n += pending_.front().unsent ? 0 : 1;
    pending_.pop_front();
  }
  counters_.lost += n;
  return n;
}

Status ExposureSlotOptions::Validate() const {
  if (!(period_ns > 0)) return InvalidArgumentError("exposure slots: period must be > 0");
  if (!(tolerance > 0 && tolerance < 0.5)) return InvalidArgumentError("exposure slots: tolerance must be in (0, 0.5)");
  if (early_ns < 0 || early_ns >= period_ns * (1 - tolerance)) {
    return InvalidArgumentError("exposure slots: early_ns must be in [0, (1 - tolerance) period)");
  }
  if (late_ns <= 0) return InvalidArgumentError("exposure slots: late limit must be > 0");
  if (capacity < 1) return InvalidArgumentError("exposure slots: capacity must be >= 1");
  return Status::Ok();
}

void ExposureSlotter::Sent(uint64_t frame_id, int64_t sent_ns) {
  if (!pending_.empty() && pending_.back().frame_id >= frame_id) return;  // ids go forward; a repeat adds nothing
  if (pending_.size() >= options_.capacity) {
    pending_.pop_front();
    ++counters_.lost;
  }
  pending_.push_back({frame_id, sent_ns});
}

std::optional<uint64_t> ExposureSlotter::Arrived(int64_t exposure_ns, int64_t arrival_ns) {
  if (exposure_ns > arrival_ns + options_.early_ns) {
    // Exposed after it arrived: the camera's clock is not the room's.
    ++counters_.mismatched;
    last_reason_ = "exposure stamped after the frame arrived: the camera clock is not the room clock";
    return std::nullopt;
  }
  const double rel = static_cast<double>(exposure_ns - options_.epoch_ns + options_.early_ns);
  if (rel < 0) {
    ++counters_.mismatched;
    last_reason_ = "exposed before the room's first trigger";
    return std::nullopt;
  }
  // The instant at or before the exposure (allowing the clocks' error): no
  // later trigger can have caused it, and an earlier one that did would have
  // exposed more than (1 − tolerance) periods late, beyond the bound below.
  const auto n = static_cast<uint64_t>(std::floor(rel / options_.period_ns));
  const double after = static_cast<double>(exposure_ns - options_.epoch_ns) - static_cast<double>(n) * options_.period_ns;
  auto it = std::find_if(pending_.begin(), pending_.end(), [&](const Pending& p) { return p.frame_id >= n; });
  const bool sent = it != pending_.end() && it->frame_id == n && it->sent_ns <= arrival_ns + options_.early_ns;
  if (last_id_.has_value() && n <= *last_id_) {
    ++(n == *last_id_ ? counters_.duplicates : counters_.mismatched);
    last_reason_ = "exposed at an instant this camera already gave (stale or repeated frame)";
    return std::nullopt;
  }
  if (!sent) {
    ++counters_.mismatched;
    last_reason_ = "no trigger was sent to this camera for the instant of its exposure";
    return std::nullopt;
  }
  // Triggers before n are answered by no frame (lost); n is answered, late or not.
  for (auto k = pending_.begin(); k != it; ++k) ++counters_.lost;
  pending_.erase(pending_.begin(), it + 1);
  last_id_ = n;
  if (after > options_.tolerance * options_.period_ns) {
    ++counters_.late;
    last_reason_ = "late: exposed too long after its trigger's instant";
    return std::nullopt;
  }
  if (arrival_ns - exposure_ns > options_.late_ns) {
    ++counters_.late;
    last_reason_ = "late: arrived after the late limit";
    return std::nullopt;
  }
  ++counters_.assigned;
  last_reason_ = "";
  return n;
}

void ExposureSlotter::Reset() {
  counters_.lost += pending_.size();
  pending_.clear();
}

uint64_t ExposureSlotter::ExpireOlderThan(int64_t now_ns, int64_t age_ns) {
  uint64_t n = 0;
  while (!pending_.empty() && now_ns - pending_.front().sent_ns > age_ns) {
    pending_.pop_front();
    ++n;
  }
  counters_.lost += n;
  return n;
}

Status SlotOptions::Validate() const {
  if (!(period_ns > 0)) return InvalidArgumentError("slot period must be > 0");
  if (!(tolerance > 0 && tolerance < 0.5)) return InvalidArgumentError("slot tolerance must be in (0, 0.5)");
  return Status::Ok();
}

std::optional<uint64_t> TimestampSlotter::Assign(int64_t t_ns) {
  const double s = static_cast<double>(t_ns - options_.epoch_ns) / options_.period_ns;
  const double slot = std::round(s);
  if (std::abs(s - slot) > options_.tolerance || slot < 0) {
    ++counters_.mismatched;
    return std::nullopt;
  }
  const auto id = static_cast<int64_t>(slot);
  if (last_slot_.has_value() && id <= *last_slot_) {
    ++(id == *last_slot_ ? counters_.duplicates : counters_.mismatched);
    return std::nullopt;
  }
  if (last_slot_.has_value()) counters_.lost += static_cast<uint64_t>(id - *last_slot_ - 1);
  last_slot_ = id;
  ++counters_.assigned;
  return static_cast<uint64_t>(id);
}

}  // namespace hullcast::capture
