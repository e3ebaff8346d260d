// The sequencer (DESIGN.md §1–2): the last live recon role. Workers finish
// frames out of order (frame-parallel pool, Franco, Ménier, Boyer & Raffin
// 2004); tracking needs them in order (§3, ordered input). The sequencer holds
// finished MeshFrames in a bounded reorder window and publishes them in
// increasing frame id.
//
// Release rule for the held frame with the smallest id (the head):
//  - at once when it is the successor of the last published frame, or when
//    the assembler says no frame in between was emitted (the frame's
//    previous_assembled_frame_id, ViewSet.previous_frame_id, is at or below
//    the last published id: the ids between were dropped by the assembler
//    for too few views and are not coming);
//  - otherwise (a gap: the frame in between is still being built, or was
//    dropped by the assembler or lost with a worker) when more than
//    `reorder_window` frames are held, or when the head has waited long
//    enough since it arrived (below). The skipped ids are counted as gaps.
// How long the head waits for a missing predecessor: `max_wait_ns`, or with
// `adaptive_wait` (default) `wait_slack_ns` plus `wait_factor` times the
// longest time a recent frame spent in the worker pool (times.recon_end −
// times.assembled, last `span_window` frames that carry both), clamped to
// [min_wait_ns, max_wait_ns]. The wait runs from the head's assembled time
// (times.assembled_wall_ns on the sequencer's clock; from its arrival when
// that is unknown or not plausible, e.g. another host's clock ahead): the
// assembler emits frames in increasing id (recon/assembler.h), so a missing
// predecessor left the assembler before the head did and, if it is coming at
// all, is out of the worker pool within about the longest pool time of that
// instant. Past that it was built much slower than usual or never built
// (dropped by the assembler, a full queue, a worker error) — and such a frame
// would otherwise hold every later one, which is what the p99 of the live
// stream was made of. `wait_slack_ns` covers an assembler that does not
// emit in order (default 5 ms: one host, in order).
// Gap notice: each published frame carries previous_frame_id, the id
// published before it (unset for the first), so a client tells a frame the
// room dropped (id − previous − 1 > 0) from one it lost itself.
// A frame whose id is not above the last published one arrives too late: it
// is dropped and counted (publishing it would break the order). Pure logic;
// time is passed in, sockets live in recon_daemon.h.
//
// Drop notices: a worker that takes a ViewSet and builds no mesh from it
// (stale: older than its max age; failed: too few usable views, an EPVH
// error) says so (AddDropped / AddDropNoticeMessage; on the socket a
// geometry-less MeshFrame under the topic kDropNoticeTopic, recon_daemon.h).
// The notice takes the frame's place in the window: when it reaches the head
// it is settled like a published frame (the order cursor moves past it)
// without anything being published, so the frames behind it go at once
// instead of waiting for a frame that will never come. Its
// previous_assembled_frame_id chains like a frame's, so a run of dropped
// frames settles in one go. Counted as `worker_dropped`, not as gaps; the
// next published frame's previous_frame_id still names the last frame
// actually published, so clients see the id gap.
//
// Empty stage: a mesh with no faces (an actor not yet in view, an empty
// room) is a valid result, not a broken hull; EPVH reports it as not closed
// (closed needs faces), so it is counted as `empty`, never as `not_closed`
// (IsEmptyHull in proto/hull_kind.h).
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/status.h"
#include "proto/messages.h"

namespace hullcast::recon {

struct SequencerOptions {
  // Frames held while waiting for a missing earlier one. With W workers a
  // frame is normally at most W − 1 frames behind its successors, so the
  // default covers pools of up to 8 workers.
  size_t reorder_window = 8;
  // How long the head of the window waits for a missing predecessor. Default
  // 250 ms: several EPVH times (a few to tens of ms per frame), short enough
  // for live display.
  int64_t max_wait_ns = 250'000'000;
  bool adaptive_wait = true;
  int64_t wait_slack_ns = 5'000'000;
  double wait_factor = 2.0;
  int64_t min_wait_ns = 5'000'000;
  size_t span_window = 32;
  // A frame id this far below the last published one means the cameras
  // restarted their trigger count: the sequence restarts instead of dropping
  // every new frame as late.
  uint64_t restart_gap = 1000;
  Status Validate() const;
};

struct SequencerSummary {
  uint64_t received = 0;
  uint64_t published = 0;
  uint64_t late = 0;         // arrived after a later frame was published: dropped
  uint64_t duplicates = 0;   // same frame id twice (held or just published): dropped
  uint64_t gaps = 0;         // frame ids skipped when the window was released past them
  uint64_t known_gaps = 0;   // of which the assembler said it never emitted them (no wait)
  uint64_t restarts = 0;
  uint64_t bad = 0;          // payloads that did not parse or validate
  uint64_t partial = 0;      // published frames built from a partial ViewSet
  uint64_t not_closed = 0;   // published frames whose non-empty mesh was not closed or not manifold
  uint64_t empty = 0;        // published frames with an empty hull (nothing in view): valid, not "not closed"
  uint64_t worker_dropped = 0;  // drop notices settled: frames a worker took and built no mesh from
  uint64_t late_notices = 0;    // drop notices for a frame the sequencer had already moved past
  double wait_ms = 0;        // current wait for a missing predecessor
  size_t held = 0;           // frames in the window now
  double hold_ms_mean = 0;   // time frames spent in the window
  double hold_ms_max = 0;
  std::string ToString() const;
};

class Sequencer {
 public:
  // Options must be valid (a programming error throws std::invalid_argument).
  // `wall_clock` stamps times.published_wall_ns; default WallNanos.
  explicit Sequencer(SequencerOptions options, std::function<int64_t()> wall_clock = {});

  // Parses and validates a worker's message; frames ready to publish, in
  // order, are appended to `out`. Bad input is counted and returned, never thrown.
  Status AddMessage(std::string_view payload, int64_t now_ns, std::vector<v1::MeshFrame>* out);
  void Add(v1::MeshFrame frame, int64_t now_ns, std::vector<v1::MeshFrame>* out);
  // A worker's drop notice (see the top): frame id, the assembler's previous
  // frame and the assembled time of the frame it will not deliver. The
  // message form parses a geometry-less MeshFrame (bad input counted in `bad`).
  Status AddDropNoticeMessage(std::string_view payload, int64_t now_ns, std::vector<v1::MeshFrame>* out);
  void AddDropped(const v1::MeshFrame& notice, int64_t now_ns, std::vector<v1::MeshFrame>* out);
  // Releases what the window or the wait limit allows now.
  void Poll(int64_t now_ns, std::vector<v1::MeshFrame>* out);
  // When Poll may next release something, nullopt when nothing is held.
  std::optional<int64_t> NextDeadline() const;
  // Publishes everything held (shutdown).
  void Flush(int64_t now_ns, std::vector<v1::MeshFrame>* out);

  // The last frame id settled in order: published, or dropped by a worker.
  std::optional<uint64_t> last_settled() const { return last_; }
  std::optional<uint64_t> last_published() const { return last_published_; }
  // How long the head now waits for a missing predecessor (see the top).
  int64_t WaitNs() const;
  const SequencerSummary& summary() const { return summary_; }

 private:
  struct Held {
    v1::MeshFrame frame;
    int64_t arrived_ns;
    int64_t wait_from_ns;  // the assembled time on the now_ns clock, or arrived_ns (see the top)
    std::optional<uint64_t> previous_assembled;  // the assembler's previous frame (see the top)
    bool dropped = false;  // a worker's drop notice: settles the id, publishes nothing
  };
  // The common path of Add and AddDropped.
  void Insert(v1::MeshFrame frame, bool dropped, int64_t now_ns, std::vector<v1::MeshFrame>* out);
  // Whether the head `id` may go now without waiting for a missing predecessor.
  bool NothingMissingBefore(uint64_t id, const Held& head) const;
  void Release(int64_t now_ns, std::vector<v1::MeshFrame>* out);

  SequencerOptions options_;
  std::function<int64_t()> wall_clock_;
  void NoteSpan(const v1::MeshFrame& frame);

  std::map<uint64_t, Held> held_;
  std::deque<int64_t> spans_;  // recent recon_end − assembled, ns
  std::optional<uint64_t> last_;            // last settled id (the order cursor)
  std::optional<uint64_t> last_published_;  // last published id (the clients' gap notice)
  double hold_ms_sum_ = 0;
  SequencerSummary summary_;
};

}  // namespace hullcast::recon
