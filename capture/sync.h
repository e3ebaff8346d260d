// Frame ids across cameras (issue 5, DESIGN.md §1): every view of one instant
// carries the same frame id, on every camera of every host, so the recon
// assembler can group them; a view whose id is uncertain is dropped and counted,
// never published under a wrong id.
//
// Software trigger. The daemon fires trigger n (the room's trigger count) on
// every camera; a camera answers each trigger it accepts with one frame, and its
// GVSP block id advances by one per frame it produced, including frames lost on
// the wire (the simulator's drop fault: the record keeps their ids, the receiver
// never sees them). So a camera's k-th frame answers the k-th trigger that
// reached it, and the gap between consecutive block ids says how many frames
// were lost in between. TriggerLedger keeps, per camera, the room ids of the
// triggers that were sent successfully (a trigger whose GVCP write failed never
// reached the camera and is not kept); a frame whose block id advanced by d
// consumes d ledger entries — the first d − 1 are lost views (counted), the last
// is its id. The simulator's trigger record counts the same way (trigger index =
// frames the camera produced), which the capture_sim integration test checks.
// A frame without a pending trigger (a stray frame of an earlier session, a block
// id that went backwards) is a mismatch: dropped, counted, and the ledger is
// re-anchored on the next frame.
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
class TriggerLedger {
 public:
  // Bounded: a camera that never answers does not grow it without end; the
  // oldest trigger is then counted lost.
  explicit TriggerLedger(size_t capacity = 256) : capacity_(capacity) {}

  // A trigger with room id `frame_id` reached the camera at `sent_ns` (monotonic).
  void Sent(uint64_t frame_id, int64_t sent_ns);
  // The trigger `frame_id` did not go out after all (its GVCP write failed):
  // forgotten if it is still pending.
  void Unsend(uint64_t frame_id);
  // A frame with GVSP block id `block_id` arrived at `arrival_ns`: its room id, or
  // nullopt when it has none (counted as mismatched). Triggers older than
  // `late_ns` before arrival whose frames never came are counted lost.
  std::optional<uint64_t> Arrived(uint64_t block_id, int64_t arrival_ns);
  // Forgets the block id sequence (camera reopened: block ids restart) and the
  // pending triggers (they went to the old session).
  void Reset();
  // Triggers sent more than `age_ns` before `now_ns` are lost: their frames are
  // not coming (the device's frame retention is shorter). Returns how many.
  uint64_t ExpireOlderThan(int64_t now_ns, int64_t age_ns);

  size_t pending() const { return pending_.size(); }
  const SyncCounters& counters() const { return counters_; }

 private:
  struct Pending {
    uint64_t frame_id;
    int64_t sent_ns;
  };
  size_t capacity_;
  std::deque<Pending> pending_;
  std::optional<uint64_t> last_block_;
  uint64_t last_id_ = 0;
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
