// The live tracking service (DESIGN.md §2, issue 7): SUB to the recon
// sequencer's meshes (mesh_pub, topic "mesh"; the sequencer binds, we
// connect), one TrackFrame per MeshFrame tracked (tracking/tracker.h) and
// published on track_pub (topic "track"; we bind). Bad messages are counted
// and logged, never abort. A tracker slower than the mesh rate sees only the
// newest MeshFrame (transport::LiveReceiver with one message kept, older ones
// counted as dropped) instead of building up a queue and latency.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "core/clock.h"
#include "core/config.h"
#include "core/status.h"
#include "core/transport.h"
#include "proto/messages.h"
#include "tracking/tracker.h"

namespace hullcast::tracking {

struct TrackServiceOptions {
  // Endpoint specs (core/transport.h Endpoint: '@' binds, '>' connects;
  // without a prefix the mesh side connects and the track side binds).
  std::string mesh_endpoint = "tcp://127.0.0.1:7120";
  std::string track_endpoint = "tcp://127.0.0.1:7130";
  std::string mesh_topic = "mesh";
  std::string track_topic = "track";
  TrackerOptions tracker;
  // How long one Step waits for a mesh before returning (bounds the stop latency).
  std::chrono::milliseconds poll{100};
  // Send the per-vertex primary segment ids (TrackFrame.vertex_segments) and
  // the other memberships within ε (TrackFrame.overlaps).
  bool vertex_segments = true;
  bool overlaps = true;
  // Tracked points per segment sent as TrackFrame.points (evenly chosen from
  // the segment's point set; 0 = none) and, for each live segment, the
  // trajectory of its centroid over the tracker's window (TrackFrame.trajectories).
  size_t points_per_segment = 8;
  bool trajectories = true;
  Status Validate() const;
  // Endpoints from config.endpoints; tracker knobs from the `tracking:`
  // section: epsilon, target_vertices, max_points_per_segment,
  // icp_points_per_segment, window_frames, region_min_vertices,
  // retire_reliability, retire_after_frames, icp_iterations, points_per_segment.
  static Result<TrackServiceOptions> FromConfig(const StudioConfig& config);
};

struct TrackServiceCounters {
  uint64_t received = 0;        // MeshFrames taken for processing
  uint64_t published = 0;       // TrackFrames sent
  uint64_t bad_messages = 0;    // did not parse / validate / decode
  uint64_t dropped = 0;         // superseded by a newer MeshFrame before we got to them
  uint64_t degenerate = 0;      // meshes the tracker skipped with a warning
  uint64_t publish_errors = 0;
  double last_ms = 0.0;         // tracking time of the last frame
};

// Track ids of TrackFrame.points / trajectories: segment id in the high 32
// bits, the point's stable id within the segment in the low ones; a
// segment's centroid track uses kCentroidPoint.
inline constexpr uint32_t kCentroidPoint = 0xFFFFFFFFu;
inline uint64_t TrackId(uint32_t segment, uint32_t point) { return (uint64_t{segment} << 32) | point; }

// TrackFrame for a tracked mesh: frame id and stage times of the MeshFrame,
// segments, primary ids and overlaps (as the options say), tracked points
// (needs TrackerOptions::report_points) and, with `tracker`, the centroid
// trajectories over its window.
v1::TrackFrame ToTrackFrame(const v1::MeshFrame& mesh, const TrackerFrame& tracked, const TrackServiceOptions& options,
                            const Tracker* tracker = nullptr);

class TrackService {
 public:
  static Result<std::unique_ptr<TrackService>> Create(const TrackServiceOptions& options);

  // The address the track PUB is bound to (resolved when bound to port *).
  std::string track_address() const { return track_address_; }
  // Waits up to `deadline` for a MeshFrame and handles it. true when a
  // TrackFrame was published. Errors only for a closed context / sockets.
  Result<bool> Step(const Deadline& deadline);
  // Steps until `stop` is set.
  Status Run(const std::atomic<bool>& stop);

  const TrackServiceCounters& counters() const { return counters_; }
  const Tracker& tracker() const { return tracker_; }

 private:
  TrackService(const TrackServiceOptions& options, Tracker tracker, transport::LiveReceiver receiver,
               zmq::socket_t pub)
      : options_(options), tracker_(std::move(tracker)), receiver_(std::move(receiver)), pub_(std::move(pub)) {}

  TrackServiceOptions options_;
  Tracker tracker_;
  transport::LiveReceiver receiver_;
  zmq::socket_t pub_;
  std::string track_address_;
  TrackServiceCounters counters_;
};

}  // namespace hullcast::tracking
