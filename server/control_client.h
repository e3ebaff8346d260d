// Client side of the control API (issue 6): a DEALER round trip to the
// ControlServer's ROUTER, and the gateway's HTTP routes /api/record and
// /api/control mapped onto it.
//
// Why a worker thread: the gateway calls its HTTP handlers on an Asio I/O
// thread, the same threads that write WebSocket frames. A control round trip
// may take up to `timeout` (a recording start opens files); doing it inline
// would stall every client on that thread. ControlClient queues the request
// and answers from its own thread; the Respond callback posts back to the
// HTTP session.
//
// The token: the serve process adds security.control_token to every request it
// forwards, so the browser never holds the token, and the ControlServer checks
// it exactly as for any other client (a wrong token in the config fails like a
// wrong token anywhere).
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <string>
#include <thread>

#include "core/status.h"
#include "proto/hullcast.pb.h"
#include "server/gateway.h"

namespace hullcast::server {

struct ControlClientOptions {
  std::string endpoint;  // the control API's ROUTER (endpoints.control)
  std::string token;     // security.control_token, added to every request
  // Round-trip deadline per request; a ControlServer that does not answer in
  // time gives DeadlineExceeded (its late reply is discarded by request id).
  std::chrono::milliseconds timeout{5000};
  size_t max_pending = 64;  // further requests are refused (Unavailable)
  Status Validate() const;
};

class ControlClient {
 public:
  using Callback = std::function<void(Result<v1::ControlReply>)>;
  explicit ControlClient(ControlClientOptions options);
  ~ControlClient();  // pending callbacks get Unavailable
  ControlClient(const ControlClient&) = delete;
  ControlClient& operator=(const ControlClient&) = delete;

  // Connects (the socket is created on the worker thread).
  Status Start();
  // Sets schema version, token and a fresh request id; `done` runs on the
  // worker thread.
  void CallAsync(v1::ControlRequest request, Callback done);
  // Blocking convenience (tests, tools).
  Result<v1::ControlReply> Call(v1::ControlRequest request);

 private:
  void Loop();
  ControlClientOptions options_;
  std::mutex mu_;
  std::condition_variable cv_;
  std::deque<std::pair<v1::ControlRequest, Callback>> queue_;
  bool stop_ = false;
  uint64_t next_id_ = 0;
  std::thread thread_;
};

// /api/record body {"action":"start"|"stop", "path":"..."}; a start without a
// path records into `default_dir` (the caller names it per session).
Result<v1::ControlRequest> RecordRequestFromJson(const std::string& body, const std::string& default_dir);
// /api/control body: the protobuf JSON mapping of ControlRequest
// ({"listCameras":{}}, {"learnBackground":{"cameraIds":["cam01"]}}, ...).
// A token in the body is ignored (the gateway adds its own).
Result<v1::ControlRequest> ControlRequestFromJson(const std::string& body);
// {"ok":true,...reply fields...} or {"ok":false,"error":..,"status_code":..}
// with the HTTP status for it (200, 400, 403, 409, 503, 500).
std::pair<unsigned, std::string> ControlReplyToHttp(const Result<v1::ControlReply>& reply);

// Installs /api/record and /api/control handlers on `gateway` that forward
// through `client`. `recording_dir_for_start` names the directory of a
// recording started without a path (called per request).
void AttachControl(Gateway& gateway, std::shared_ptr<ControlClient> client,
                   std::function<std::string()> recording_dir_for_start);

}  // namespace hullcast::server
