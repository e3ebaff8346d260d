// `hullcast monitor` (DESIGN.md §5): subscribes to any endpoint, and for each
// stream (topic) prints one line per second with fps, latency percentiles
// computed from the per-stage timestamps, message sizes and frame-id gaps, or
// with --json one JSON line per message. The logic lives here so it is
// testable without a process; app/cmd_monitor.cc is the CLI.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <map>
#include <ostream>
#include <string>
#include <string_view>
#include <vector>

#include "core/status.h"

namespace hullcast::server {

struct MonitorOptions {
  std::string endpoint;             // SUB connects (">" default; "@" binds)
  std::vector<std::string> topics;  // empty = every topic
  uint64_t count = 0;               // stop after this many messages (0 = run until stopped)
  bool json = false;                // one JSON line per message instead of per-second lines
  // Give up (DeadlineExceeded) when no message arrives for this long; 0 = wait forever.
  std::chrono::milliseconds timeout{0};
  std::chrono::milliseconds period{1000};  // per-stream line period
  Status Validate() const;
};

// What one message says about the pipeline, decoded by its topic ("mesh" →
// MeshFrame, "track" → TrackFrame, "health" → Health, "calibration" →
// Calibration; other topics: size only).
struct MessageInfo {
  std::string topic;
  size_t bytes = 0;
  bool parsed = false;
  std::string error;          // parse failure
  bool has_frame_id = false;
  uint64_t frame_id = 0;
  int64_t received_wall_ns = 0;
  // Latencies in ms, named "<from>_to_<to>", in pipeline order; only those
  // whose two timestamps are known. "end_to_end" = earliest known stage → received.
  std::vector<std::pair<std::string, double>> latencies_ms;
  uint64_t vertices = 0, faces = 0;
  std::string encoding;  // "raw" | "draco" for meshes
};
MessageInfo DescribeMessage(std::string_view topic, std::string_view payload, int64_t received_wall_ns);
std::string MessageInfoJson(const MessageInfo& info);

// Per-stream aggregation over one report period.
class StreamStats {
 public:
  void Add(const MessageInfo& info);
  // One human-readable line for the period of `seconds`, then resets the period.
  std::string ReportLine(const std::string& topic, double seconds);
  uint64_t total() const { return total_; }

 private:
  uint64_t total_ = 0, period_count_ = 0, period_bytes_ = 0, max_bytes_ = 0, gaps_ = 0, errors_ = 0;
  bool have_last_ = false;
  uint64_t last_frame_id_ = 0;
  std::vector<double> end_to_end_ms_;
};

// Percentile by nearest rank of a copy (p in [0, 1]); NaN for an empty list.
double Percentile(std::vector<double> values, double p);

// Runs until `count` messages, `stop` or the timeout. Errors: invalid
// options, a bad endpoint (InvalidArgument/Unavailable naming it), timeout.
Status RunMonitor(const MonitorOptions& options, std::ostream& out, const std::atomic<bool>& stop);

}  // namespace hullcast::server
