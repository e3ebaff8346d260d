// Recorder (issue 6): subscribes to the mesh, track and health streams and
// writes every message byte-for-byte into a recording (recording_format.h).
// Frame ids are taken from MeshFrame/TrackFrame payloads (topics "mesh*",
// "track*"); other topics are stored with frame_id 0. A payload that does not
// parse is still recorded (byte-for-byte means byte-for-byte), with frame id 0,
// and counted.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>

#include "core/status.h"
#include "server/recording_format.h"

namespace hullcast::server {

struct RecorderOptions {
  // Publisher endpoints to connect to (the config's endpoints.mesh_pub etc.);
  // an empty one is not subscribed. At least one must be set.
  std::string mesh_endpoint;
  std::string track_endpoint;
  std::string health_endpoint;
  std::string out_dir;  // must not hold a recording yet
  RecordWriterOptions writer;
  // ZeroMQ receive queue per stream; large so a slow disk does not drop
  // (PUB drops at the subscriber's HWM).
  int recv_hwm = 10000;
  Status Validate() const;
};

struct RecorderSummary {
  uint64_t recorded = 0;
  uint64_t bytes = 0;
  uint64_t mesh = 0, track = 0, health = 0;
  uint64_t unparsed_frame_ids = 0;  // payloads whose frame id could not be read
  uint64_t malformed = 0;           // messages without exactly two frames (not recorded)
  uint64_t write_errors = 0;
};

class Recorder {
 public:
  explicit Recorder(RecorderOptions options) : options_(std::move(options)) {}
  // Records until `stop` becomes true or `max_seconds` (> 0) passes, then
  // closes the recording. Errors: setup (sockets, directory) and a write
  // failure (disk full), which ends the recording with its index written.
  Status Run(const std::atomic<bool>& stop, double max_seconds = 0);
  // Live counters (readable from another thread while Run records).
  uint64_t recorded() const { return recorded_.load(); }
  const RecorderSummary& summary() const { return summary_; }

 private:
  RecorderOptions options_;
  RecorderSummary summary_;
  std::atomic<uint64_t> recorded_{0};
};

// Frame id of a mesh/track payload by topic; 0 for other topics.
Result<uint64_t> FrameIdOf(std::string_view topic, std::string_view payload);

}  // namespace hullcast::server
