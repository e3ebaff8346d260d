// Client gateway (issue 6, DESIGN.md §1–§2): subscribes to the mesh, track
// and health streams (ZeroMQ SUB), re-publishes them for native clients
// (ZeroMQ PUB on client_pub, topics "mesh", "track", "health", plus
// "calibration" when one arrives), and serves browsers over HTTP + WebSocket
// (Boost.Beast): the viewer's static files, /metrics, /calibration.json and
// one binary WebSocket message per mesh (server/ws_frame.h).
//
// Threads: one ZeroMQ thread (receives, parses, encodes each frame once per
// encoding in use, publishes, fans out) and `io_threads` Asio threads for all
// HTTP/WebSocket I/O. Each WebSocket session runs on its own strand with a
// BoundedClientQueue (drop-oldest, counted): fan-out is a post of a shared
// pointer per client, so a client whose TCP window is full only fills its own
// queue; it never blocks the ZeroMQ thread or another client's writes.
//
// HTTP routes
//   GET  /                      server/web/index.html (the viewer)
//   GET  /<file>                static files under web_root (no "..")
//   GET  /vendor/three/...      web_root/node_modules/three/{build,examples/jsm}/...
//                               (the viewer's import map points "three" here)
//   GET  /ws[?encoding=raw|draco|json]   WebSocket upgrade; raw by default.
//                               Text messages beside the binary frames:
//                               {"type":"hello"|"health"|"calibration",...} and
//                               the gap notice {"type":"gap","frame_id":N,
//                               "previous_frame_id":P,"missing":N-P-1}, sent
//                               just before mesh frame N when the room dropped
//                               the frames between (MeshFrame.previous_frame_id)
//   GET  /metrics               Prometheus text (server/metrics.h)
//   GET  /calibration.json      {"room":..,"cameras":[{"id","width","height",
//                               "K":[9],"R":[9],"t":[3]}]} (R, t: cam_from_world)
//   GET  /health.json           the latest Health as JSON (or {} before one)
//   GET  /api/status            gateway counters as JSON
//   POST /api/record            body {"action":"start"|"stop", "path":...}
//   POST /api/control           body: a JSON control request (the control
//                               API's JSON mapping of ControlRequest, minus token)
//
// Hooks for the control/recording half (issue 6, the other engineer):
//  - SetRecordHandler / SetControlHandler: the viewer's record button POSTs to
//    /api/record and tools to /api/control; the handler gets the request and a
//    Respond callback that may be called later from any thread (e.g. after a
//    ROUTER/DEALER round trip to the control API, adding
//    security.control_token itself, so the browser never holds the token).
//    Without a handler both routes answer 503 with
//    {"ok":false,"error":"... not available ..."}.
//  - AddStreamTap: called on the ZeroMQ thread with every well-formed message
//    (topic, payload bytes as received) before it is re-published, for an
//    in-process recorder. Keep it fast (copy and hand off).
//  - SetCalibration*: the supervisor (`hullcast studio`) can hand over the
//    simulator's calibration; a v1::Calibration arriving on any subscribed
//    stream with topic "calibration" replaces it too.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "core/calibration_io.h"
#include "core/config.h"
#include "core/status.h"
#include "proto/draco_codec.h"
#include "server/metrics.h"

namespace hullcast::server {

struct GatewayOptions {
  // Upstream streams (SUB, connect unless prefixed "@", core/transport.h
  // Endpoint). Empty = not subscribed.
  std::string mesh_endpoint = "tcp://127.0.0.1:7120";
  std::string track_endpoint = "tcp://127.0.0.1:7130";
  std::string health_endpoint = "tcp://127.0.0.1:7140";
  // Native clients (PUB, bind unless prefixed ">"); empty = no re-publishing.
  std::string client_pub = "tcp://127.0.0.1:7200";
  // Per-subscriber ZeroMQ high-water mark of client_pub: a native client more
  // than this many messages behind loses the newest (ZeroMQ PUB semantics);
  // small because live meshes are worthless once late.
  int client_pub_hwm = 16;
  // HTTP listen address and port; port 0 = ephemeral (tests).
  std::string http_address = "127.0.0.1";
  uint16_t http_port = 8080;
  // Static viewer files; empty = the source tree's server/web.
  std::string web_root;
  int io_threads = 2;  // Asio threads for HTTP/WebSocket
  // Messages queued per WebSocket client before the oldest is dropped. 4 at
  // 25 fps is 160 ms of slack: enough to ride out a GC pause in the browser,
  // short enough that a recovered client shows a current frame.
  size_t client_queue = 4;
  size_t max_ws_clients = 256;  // further upgrades are refused with 503
  proto::DracoOptions draco;    // for clients asking ?encoding=draco
  // Largest HTTP request body accepted (control requests are small).
  size_t max_request_body = 64 * 1024;
  // Where the viewer's record button records when it names no path
  // (`hullcast serve`: <recordings_dir>/<room>-<UTC date-time>).
  std::string recordings_dir = "recordings";

  Status Validate() const;
  // Endpoints from config.endpoints (http's host:port), the rest from the
  // `server:` section: web_root, io_threads, client_queue, client_pub_hwm,
  // max_ws_clients, draco_position_bits, draco_speed, recordings_dir. Unknown
  // keys are errors.
  static Result<GatewayOptions> FromConfig(const StudioConfig& config);
};

// The source tree's server/web (compiled in).
std::string DefaultWebRoot();

struct HttpRequestInfo {
  std::string method;  // "POST"
  std::string target;  // "/api/record"
  std::string body;
};
// status: HTTP status code; body: JSON text.
using HttpRespond = std::function<void(unsigned status, std::string body)>;
using HttpHandler = std::function<void(const HttpRequestInfo& request, HttpRespond respond)>;
using StreamTap = std::function<void(std::string_view topic, std::string_view payload)>;

// Counters of a running gateway (also exported at /metrics).
struct GatewayCounters {
  uint64_t mesh_received = 0, track_received = 0, health_received = 0, calibration_received = 0;
  uint64_t malformed = 0;          // did not parse or validate: dropped, logged
  uint64_t published = 0;          // messages re-published on client_pub
  uint64_t ws_clients = 0;         // currently connected WebSocket clients
  uint64_t ws_accepted = 0;        // ever
  uint64_t ws_sent = 0;            // messages written to WebSocket clients
  uint64_t ws_dropped = 0;         // discarded by full client queues
  uint64_t encode_errors = 0;
  // Gap notices: mesh frames whose previous_frame_id says frames were dropped
  // upstream right before them, and how many frames that was in total.
  uint64_t mesh_gaps = 0, mesh_gap_frames = 0;
  // Mesh frames by hull (proto/hull_kind.h): a non-empty mesh not closed or
  // not manifold, and an empty hull (nothing in view), which is valid.
  uint64_t mesh_not_closed = 0, mesh_empty = 0;
};

class Gateway {
 public:
  // Validates, binds client_pub and the HTTP port, connects the SUB sockets
  // and starts the threads. Errors: invalid options, address in use, bad
  // endpoint.
  static Result<std::unique_ptr<Gateway>> Start(GatewayOptions options);
  ~Gateway();  // Stop()
  Gateway(const Gateway&) = delete;
  Gateway& operator=(const Gateway&) = delete;

  // Stops accepting, closes every client, joins the threads. Idempotent.
  void Stop();

  uint16_t http_port() const;
  std::string url() const;                  // "http://127.0.0.1:<port>/"
  std::string client_pub_endpoint() const;  // the bound address, e.g. "tcp://127.0.0.1:41234"
  GatewayCounters counters() const;
  MetricsRegistry& metrics();
  const GatewayOptions& options() const;

  void SetRecordHandler(HttpHandler handler);
  void SetControlHandler(HttpHandler handler);
  void AddStreamTap(StreamTap tap);
  void SetCalibration(const std::string& room, const std::vector<CameraCalibration>& cameras);
  // Serves the calibration named in the config (empty path = none yet).
  Status SetCalibrationFromFile(const std::string& room, const std::string& path);

  struct Impl;

 private:
  explicit Gateway(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// {"room":..,"cameras":[...]} as served at /calibration.json.
std::string CalibrationToJson(const std::string& room, const std::vector<CameraCalibration>& cameras);

}  // namespace hullcast::server
