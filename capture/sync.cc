#include "capture/sync.h"

#include <cmath>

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

void TriggerLedger::Sent(uint64_t frame_id, int64_t sent_ns) {
  if (pending_.size() >= capacity_) {
    pending_.pop_front();
    ++counters_.lost;
  }
  pending_.push_back({frame_id, sent_ns});
}

void TriggerLedger::Unsend(uint64_t frame_id) {
  for (auto it = pending_.end(); it != pending_.begin();) {
    --it;
    if (it->frame_id == frame_id) {
      pending_.erase(it);
      return;
    }
  }
}

std::optional<uint64_t> TriggerLedger::Arrived(uint64_t block_id, int64_t /*arrival_ns*/) {
  uint64_t id = 0;
  if (!last_block_.has_value()) {
    // Anchor: the first frame of a session answers the oldest pending trigger.
    if (pending_.empty()) {
      ++counters_.mismatched;
      return std::nullopt;
    }
    id = pending_.front().frame_id;
  } else {
    const int64_t d = GvspBlockDelta(*last_block_, block_id);
    if (d <= 0) {
      // Repeated or backwards block id: a stale frame of an earlier session or
      // a rebooted camera. Re-anchor on the next frame.
      ++counters_.mismatched;
      last_block_.reset();
      return std::nullopt;
    }
    // The camera produced d frames since the last one we saw: d − 1 were lost,
    // and this one answers the trigger d counts later (the camera's own frame
    // count, which is also what the simulator records as the trigger index).
    id = last_id_ + static_cast<uint64_t>(d);
    counters_.lost += static_cast<uint64_t>(d - 1);
  }
  last_block_ = block_id;
  last_id_ = id;
  if (pending_.empty() || pending_.back().frame_id < id) {
    // A frame for a trigger not yet sent: the camera produced frames we did
    // not ask for (free run, another client's triggers). No id is trustworthy.
    ++counters_.mismatched;
    counters_.lost += pending_.size();
    pending_.clear();
    last_block_.reset();
    return std::nullopt;
  }
  // Triggers up to this id are answered (or their frames lost, counted above).
  while (!pending_.empty() && pending_.front().frame_id <= id) pending_.pop_front();
  ++counters_.assigned;
  return id;
}

void TriggerLedger::Reset() {
  counters_.lost += pending_.size();
  pending_.clear();
  last_block_.reset();
}

uint64_t TriggerLedger::ExpireOlderThan(int64_t now_ns, int64_t age_ns) {
  uint64_t n = 0;
  // Only for triggers the camera certainly never answered (age well beyond
  // its frame retention): the block-id anchor stays, so the next frame maps
  // to the next pending trigger.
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
