// Control API (issue 6, DESIGN.md §2): a ROUTER socket on endpoints.control
// answering ControlRequest with ControlReply. Every request must carry the
// configured security.control_token; with no token configured every request
// is refused (a control port must never be open by accident).
//
// Commands:
//  - start_recording / stop_recording: runs a Recorder (server/recorder.h)
//    in a thread of this process, on the configured mesh/track/health
//    endpoints, into start_recording.path; replies with RecordingStatus.
//  - list_cameras: the latest CameraHealth of every camera seen on the health
//    stream (SUB on endpoints.health_pub), sorted by camera id.
//  - learn_background: forwarded to the capture side. The server binds a PUB
//    socket on `capture_command_endpoint` (endpoints.capture_control); the
//    forwarded command is the ControlRequest (token cleared) published under
//    topic "control.all" (its camera_ids say which cameras). Capture daemons
//    SUB to "control.all" and "control.<their camera id>"
//    (capture/capture_daemon.h). The reply says the command was forwarded,
//    not that a camera applied it (that shows in the health stream:
//    background_age_s restarts).
//  - set_exposure / set_gain: refused with FailedPrecondition ("not supported
//    at run time"): cameras take exposure and gain from the config when they
//    are configured, and no backend changes them while acquiring.
// Requests that do not parse, fail Validate, or carry the wrong token get an
// error reply (ok=false, status_code, error), are logged and counted; the
// server never aborts on them. Frames: a DEALER client sends [payload], a
// REQ client [empty, payload]; the reply keeps the envelope.
#pragma once

#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <thread>

#include "core/config.h"
#include "core/status.h"
#include "proto/hullcast.pb.h"
#include "server/recorder.h"

namespace hullcast::server {

struct ControlOptions {
  std::string control_endpoint = "tcp://127.0.0.1:7300";  // bound (ROUTER)
  std::string token;                                      // security.control_token; empty = refuse all
  std::string health_endpoint;                            // connected (SUB); empty = no camera list
  std::string capture_command_endpoint = "tcp://127.0.0.1:7310";  // bound (PUB) for forwarded commands
  // Streams the recorder records (the config's mesh/track/health_pub).
  std::string mesh_endpoint, track_endpoint, record_health_endpoint;
  RecordWriterOptions writer;
  Status Validate() const;
  // control, capture_control, token, health and recorded streams from the
  // studio config.
  static ControlOptions FromConfig(const StudioConfig& config);
};

struct ControlCounters {
  uint64_t requests = 0;
  uint64_t ok = 0;
  uint64_t refused = 0;    // wrong or missing token
  uint64_t malformed = 0;  // unparsable bytes, bad envelope, failed Validate
  uint64_t failed = 0;     // valid request whose command failed
  uint64_t forwarded = 0;  // commands published to the capture side
  uint64_t health_messages = 0;
};

class ControlServer {
 public:
  explicit ControlServer(ControlOptions options);
  ~ControlServer();  // stops a running recording
  // Binds/connects the sockets; endpoint() then gives the bound addresses.
  Status Open();
  std::string control_endpoint() const;
  std::string capture_command_endpoint() const;
  // Serves until `stop`. Open() first.
  Status Run(const std::atomic<bool>& stop);
  ControlCounters counters() const;

  // One request's bytes to its reply (what Run does per message).
  v1::ControlReply Handle(std::string_view request_bytes);

 private:
  struct Impl;
  v1::ControlReply Error(uint64_t request_id, const Status& s);
  void StopRecording(v1::RecordingStatus* status);

  ControlOptions options_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace hullcast::server
