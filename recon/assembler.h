// The assembler (DESIGN.md §1–2): the first live recon role. Capture daemons
// publish one SilhouetteFrame per camera and frame; the assembler groups them
// by frame id and hands one ViewSet per frame to the worker pool.
//
// A frame is emitted
//  - as soon as every expected camera has delivered (complete), or
//  - as soon as every camera still missing is known not to deliver it
//    (settled). A camera is known not to deliver frame f when
//     * its next view said it dropped the frames in between
//       (SilhouetteFrame.dropped_before > 0 on a later frame id), or
//     * it has already delivered a later frame (`camera_streams_in_order`:
//       capture publishes a camera's views in frame order from one thread
//       through one PUB socket, and ZeroMQ keeps the order of a connection,
//       so a view of f behind a view of f + 1 cannot come), or
//     * it is absent (optional, `absent_after_frames`, off by default): its
//       newest view is that many frame ids behind f (a camera that stalls or
//       lags, e.g. an overloaded host, is waited for by at most
//       absent_after_frames − 1 frames; when its views catch up it is
//       expected again).
//    Waiting for a view that is not coming only adds latency, and a late
//    view must not hold the frames behind it; or
//  - at its deadline (measured from the arrival of its first view) when at
//    least `min_cameras` views are there (partial; the missing ids go into
//    ViewSet.missing_camera_ids), or
//    The deadline is fixed (deadline_ns) or adaptive (`adaptive_window` > 0):
//    derived from how far apart the views of recent frames arrived, see
//    AssemblerOptions; or
//  - earlier, when more than `max_frames_in_flight` frames are open and it is
//    the oldest (same rule: partial if enough views, else dropped).
// Each emitted ViewSet names the one emitted before it (previous_frame_id,
// unset for the first and after a trigger-count restart), so the sequencer
// knows which ids in between will never come and need not wait for them.
// Frames leave in increasing frame id: closing a frame first closes every
// open frame below it (by the same rule). Once a later frame is out the
// earlier one could only reach the sequencer after it and be dropped there as
// late; and the sequencer relies on the order (a frame's missing predecessor
// was assembled before it, recon/sequencer.h).
// Frames settled or at their deadline with fewer than `min_cameras` views are
// dropped. Views that arrive for a frame already emitted or
// dropped are late; a second view of a camera for an open frame is a
// duplicate; undecodable, wrong-version, invalid or unknown-camera messages
// are bad. All of these are counted (and logged at debug level) and never
// stop the assembler (DESIGN.md §6).
//
// This file is pure logic: time is passed in (monotonic nanoseconds), so tests
// drive deadlines with an injected clock; sockets live in recon_daemon.h.
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "core/status.h"
#include "proto/messages.h"

namespace hullcast::recon {

struct AssemblerOptions {
  // Camera ids (capture topics) that make a complete frame, in the order the
  // ViewSet lists them. Required (non-empty, unique).
  std::vector<std::string> expected_camera_ids;
  // Fewest views a partial frame may be built from. EPVH needs two views to
  // bound anything; fewer than about half the ring gives a hull too coarse to
  // be worth sending, so configs usually set more. 0 = every expected camera
  // (no partial frames).
  size_t min_cameras = 2;
  // How long a frame waits for its missing views after its first view
  // arrived. Default 60 ms = 1.5 frame periods at 25 Hz: the views of one
  // trigger arrive within a few ms of each other, so a view more than half a
  // period behind the first one belongs to a camera that lost the frame.
  int64_t deadline_ns = 60'000'000;
  // Adaptive deadline (0 = off, the fixed deadline_ns): the deadline a new
  // frame gets is adaptive_factor × the adaptive_quantile of the arrival
  // spreads of the last adaptive_window frames + adaptive_slack_ns, at least
  // adaptive_min_ns and at most deadline_ns. A frame's spread is the time
  // from its first view to its last, late views included (the finished
  // frames' first arrival times are kept for them), so a deadline that
  // closes frames too early still sees the views it cut off and grows
  // again. Why: a fixed 1.5 frame periods is most of a 60 ms trigger-to-
  // browser budget, paid in full by every frame that misses a view, while
  // the views of one trigger usually arrive within a few ms of each other;
  // the wait a frame needs is what the room's cameras show, not a constant.
  // Until adaptive_min_samples frames have been seen, deadline_ns applies.
  size_t adaptive_window = 0;
  double adaptive_quantile = 0.95;
  double adaptive_factor = 1.25;
  int64_t adaptive_slack_ns = 3'000'000;
  int64_t adaptive_min_ns = 8'000'000;
  size_t adaptive_min_samples = 20;
  // See the top: a camera's view behind its view of a later frame is never
  // waited for. Turn off only for sources that reorder one camera's views.
  bool camera_streams_in_order = true;
  // A camera whose newest view is this many frame ids behind a frame is not
  // waited for by it (absent; 0 = off, the default). Off by default: ids
  // alone cannot tell a camera that lags (its view of f comes periods later,
  // past the deadline) from one that dropped a few frames and is back in step
  // (its view of f comes a few ms after the others') — the rule would close
  // the resuming frame just before that view (integration_recon_live's
  // starved frames 44–45 then lose frame 46). For rooms whose capture sets
  // dropped_before on every drop, in-order streams already settle such
  // frames; this is for capture hosts that lag.
  uint64_t absent_after_frames = 0;
  // Open frames kept at most (bounded memory): when a view opens one more,
  // the oldest open frame is closed early.
  size_t max_frames_in_flight = 8;
  // Finished frame ids remembered to classify late views (bounded memory).
  size_t history = 256;
  // A frame id this far below the newest finished one means the cameras
  // restarted their trigger count: history is cleared instead of calling
  // every new view late.
  uint64_t restart_gap = 1000;

  // Number of views a partial frame needs, min_cameras resolved.
  size_t RequiredViews() const { return min_cameras == 0 ? expected_camera_ids.size() : min_cameras; }
  Status Validate() const;
};

struct AssemblerSummary {
  uint64_t received = 0;        // messages handed in (good or bad)
  uint64_t views = 0;           // valid views accepted into an open frame
  uint64_t complete = 0;        // ViewSets with every expected camera
  uint64_t partial = 0;         // ViewSets emitted with missing cameras (or a partial view)
  uint64_t dropped = 0;         // frames closed with fewer than min_cameras views
  uint64_t evicted = 0;         // frames closed early by max_frames_in_flight (also in partial/dropped)
  uint64_t late = 0;            // views for a frame already emitted or dropped
  uint64_t duplicates = 0;      // second view of a camera for an open frame
  uint64_t missing_views = 0;   // sum of missing cameras over emitted partial frames
  uint64_t restarts = 0;        // frame-id restarts detected
  uint64_t settled = 0;         // closed before the deadline: every missing camera known not to deliver (see top)
  uint64_t closed_in_order = 0; // closed early because a later frame was emitted (also in partial/dropped)
  // Bad messages, by cause.
  uint64_t corrupt = 0;         // bytes that do not parse
  uint64_t schema_mismatch = 0; // wrong schema_version
  uint64_t invalid = 0;         // parses but fails proto::Validate
  uint64_t unknown_camera = 0;  // camera id not expected
  uint64_t topic_mismatch = 0;  // topic frame is not the camera id
  size_t in_flight = 0;         // open frames now
  // Latency from a frame's first view to its emission (monotonic), emitted frames.
  double assembly_ms_mean = 0;
  double assembly_ms_max = 0;
  double deadline_ms = 0;       // the deadline a frame opened now gets (adaptive or fixed)

  uint64_t bad() const { return corrupt + schema_mismatch + invalid + unknown_camera + topic_mismatch; }
  uint64_t emitted() const { return complete + partial; }
  std::string ToString() const;
};

class Assembler {
 public:
  // Options must be valid (a programming error throws std::invalid_argument).
  // `wall_clock` stamps ViewSet.assembled_wall_ns; default core/clock.h WallNanos.
  explicit Assembler(AssemblerOptions options, std::function<int64_t()> wall_clock = {});

  // One received message, [topic, payload] (topic may be empty when not
  // known). Parses and validates; ViewSets ready now are appended to `out`.
  // Returns the reason a message was rejected (also counted), OK otherwise;
  // never throws on any input.
  Status AddMessage(std::string_view topic, std::string_view payload, int64_t now_ns, std::vector<v1::ViewSet>* out);
  // An already parsed view (still validated here).
  Status AddView(v1::SilhouetteFrame view, int64_t now_ns, std::vector<v1::ViewSet>* out);
  // Closes every frame whose deadline has passed.
  void Poll(int64_t now_ns, std::vector<v1::ViewSet>* out);
  // Earliest deadline of an open frame, nullopt when none is open.
  std::optional<int64_t> NextDeadline() const;
  // The wait a frame opened now gets after its first view (ns).
  int64_t CurrentDeadline() const;
  // Closes every open frame now (shutdown): partial or dropped by the same rule.
  void Flush(int64_t now_ns, std::vector<v1::ViewSet>* out);

  const AssemblerSummary& summary() const { return summary_; }
  const AssemblerOptions& options() const { return options_; }

 private:
  struct OpenFrame {
    uint64_t frame_id = 0;
    int64_t first_ns = 0;
    int64_t last_ns = 0;  // arrival of its newest view
    int64_t deadline_ns = 0;
    std::vector<std::optional<v1::SilhouetteFrame>> views;  // by expected index
    std::vector<bool> given_up;  // by expected index: the camera dropped this frame
    size_t count = 0;
  };
  // What the assembler knows of each expected camera's stream.
  struct CameraStream {
    bool seen = false;
    uint64_t last_frame_id = 0;  // of its newest view
  };
  Status AddParsed(v1::SilhouetteFrame view, int64_t now_ns, std::vector<v1::ViewSet>* out);
  bool Settled(const OpenFrame& f) const;
  // Whether camera `cam` is known not to deliver frame `f` (see the top).
  bool GivenUp(const OpenFrame& f, size_t cam) const;
  void CloseSettled(int64_t now_ns, std::vector<v1::ViewSet>* out);
  // Closes `it` and, first, every open frame below it (frames leave in id order).
  void Close(std::map<uint64_t, OpenFrame>::iterator it, int64_t now_ns, bool evicted, std::vector<v1::ViewSet>* out);
  void CloseOne(std::map<uint64_t, OpenFrame>::iterator it, int64_t now_ns, bool evicted, std::vector<v1::ViewSet>* out);
  void Remember(uint64_t frame_id);
  // Adaptive deadline: a finished frame's arrival spread, and a late view's.
  void RecordSpread(uint64_t frame_id, int64_t first_ns, int64_t last_ns);
  void RecordLateView(uint64_t frame_id, int64_t now_ns);
  bool IsFinished(uint64_t frame_id) const;

  AssemblerOptions options_;
  std::function<int64_t()> wall_clock_;
  std::unordered_map<std::string, size_t> index_of_;  // camera id → expected index
  std::map<uint64_t, OpenFrame> open_;                // by frame id
  std::deque<uint64_t> finished_order_;               // oldest first, bounded by history
  std::unordered_set<uint64_t> finished_;
  std::optional<uint64_t> newest_finished_;
  std::optional<uint64_t> forgotten_max_;             // largest id dropped from the history
  std::optional<uint64_t> last_emitted_;              // id of the last ViewSet emitted
  std::vector<CameraStream> streams_;                 // by expected index
  struct Spread {
    uint64_t frame_id;
    int64_t first_ns;
    int64_t spread_ns;
  };
  std::deque<Spread> spreads_;                        // the last adaptive_window finished frames
  int64_t current_deadline_ns_ = 0;
  double assembly_ms_sum_ = 0;
  AssemblerSummary summary_;
};

}  // namespace hullcast::recon
