#include "server/gateway.h"

#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/strand.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>

#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>
#include <thread>
#include <unordered_set>

#include "core/clock.h"
#include "core/log.h"
#include "core/transport.h"
#include "proto/convert.h"
#include "proto/hull_kind.h"
#include "server/client_queue.h"
#include "server/ws_frame.h"

namespace hullcast::server {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;

namespace {

auto& Logger() {
  static auto log = Log("server");
  return log;
}

std::string NotAvailableJson(const std::string& what) {
  return "{\"ok\":false,\"error\":\"" + JsonEscape(what) +
         " is not available: no control API is connected to this gateway\"}";
}

const char* MimeType(const std::string& path) {
  const std::string ext = std::filesystem::path(path).extension().string();
  if (ext == ".html" || ext == ".htm") return "text/html; charset=utf-8";
  if (ext == ".js" || ext == ".mjs") return "text/javascript; charset=utf-8";
  if (ext == ".json") return "application/json";
  if (ext == ".css") return "text/css; charset=utf-8";
  if (ext == ".png") return "image/png";
  if (ext == ".svg") return "image/svg+xml";
  if (ext == ".wasm") return "application/wasm";
  if (ext == ".ico") return "image/x-icon";
  return "application/octet-stream";
}

// Split "/ws?encoding=draco" into path and the value of one query key.
std::string QueryValue(std::string_view target, std::string_view key) {
  const size_t q = target.find('?');
  if (q == std::string_view::npos) return {};
  std::string_view query = target.substr(q + 1);
  while (!query.empty()) {
    const size_t amp = query.find('&');
    std::string_view pair = query.substr(0, amp);
    const size_t eq = pair.find('=');
    if (pair.substr(0, eq) == key) return std::string(eq == std::string_view::npos ? "" : pair.substr(eq + 1));
    if (amp == std::string_view::npos) break;
    query = query.substr(amp + 1);
  }
  return {};
}
std::string_view PathOf(std::string_view target) { return target.substr(0, target.find('?')); }
std::string_view Sv(beast::string_view s) { return {s.data(), s.size()}; }

Result<std::string> ReadWholeFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return NotFoundError(path.string());
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace

std::string DefaultWebRoot() { return HULLCAST_WEB_DIR; }

// ---------------------------------------------------------------------------
// Options

Status GatewayOptions::Validate() const {
  if (mesh_endpoint.empty() && track_endpoint.empty() && health_endpoint.empty())
    return InvalidArgumentError("gateway: no upstream endpoint (mesh, track, health all empty)");
  if (io_threads < 1 || io_threads > 64)
    return InvalidArgumentError("gateway: io_threads " + std::to_string(io_threads) + " is out of range [1, 64]");
  if (client_queue < 1 || client_queue > 1024)
    return InvalidArgumentError("gateway: client_queue " + std::to_string(client_queue) + " is out of range [1, 1024]");
  if (client_pub_hwm < 1) return InvalidArgumentError("gateway: client_pub_hwm must be > 0");
  if (max_ws_clients < 1) return InvalidArgumentError("gateway: max_ws_clients must be > 0");
  if (http_address.empty()) return InvalidArgumentError("gateway: http_address is empty");
  HC_RETURN_IF_ERROR(draco.Validate());
  return Status::Ok();
}

Result<GatewayOptions> GatewayOptions::FromConfig(const StudioConfig& config) {
  GatewayOptions o;
  o.mesh_endpoint = config.endpoints.mesh_pub;
  o.track_endpoint = config.endpoints.track_pub;
  o.health_endpoint = config.endpoints.health_pub;
  o.client_pub = config.endpoints.client_pub;
  // endpoints.http: "http://host:port".
  std::string http_spec = config.endpoints.http;
  const std::string where = config.source + ": endpoints.http";
  if (http_spec.rfind("http://", 0) == 0) http_spec = http_spec.substr(7);
  while (!http_spec.empty() && http_spec.back() == '/') http_spec.pop_back();
  const size_t colon = http_spec.rfind(':');
  if (colon == std::string::npos || colon == 0)
    return InvalidArgumentError(where + ": '" + config.endpoints.http + "' is not http://host:port");
  o.http_address = http_spec.substr(0, colon);
  try {
    const int port = std::stoi(http_spec.substr(colon + 1));
    if (port < 0 || port > 65535) throw std::out_of_range("port");
    o.http_port = static_cast<uint16_t>(port);
  } catch (const std::exception&) {
    return InvalidArgumentError(where + ": '" + config.endpoints.http + "' has no valid port");
  }
  if (o.http_address == "*") o.http_address = "0.0.0.0";

  const YAML::Node& s = config.server;
  const std::string sw = config.source + ": server";
  if (s.IsDefined() && !s.IsNull()) {
    if (!s.IsMap()) return InvalidArgumentError(sw + ": must be a map");
    static const std::unordered_set<std::string> known = {"web_root", "io_threads", "client_queue",
                                                          "client_pub_hwm", "max_ws_clients",
                                                          "draco_position_bits", "draco_speed", "recordings_dir"};
    for (const auto& kv : s) {
      const std::string key = kv.first.as<std::string>();
      if (!known.count(key)) return InvalidArgumentError(sw + "." + key + ": unknown key");
    }
    int io_threads = o.io_threads, queue = static_cast<int>(o.client_queue), hwm = o.client_pub_hwm;
    int max_clients = static_cast<int>(o.max_ws_clients);
    HC_RETURN_IF_ERROR(ReadOptional(s, "web_root", sw, &o.web_root));
    HC_RETURN_IF_ERROR(ReadOptional(s, "recordings_dir", sw, &o.recordings_dir));
    HC_RETURN_IF_ERROR(ReadOptional(s, "io_threads", sw, &io_threads));
    HC_RETURN_IF_ERROR(ReadOptional(s, "client_queue", sw, &queue));
    HC_RETURN_IF_ERROR(ReadOptional(s, "client_pub_hwm", sw, &hwm));
    HC_RETURN_IF_ERROR(ReadOptional(s, "max_ws_clients", sw, &max_clients));
    HC_RETURN_IF_ERROR(ReadOptional(s, "draco_position_bits", sw, &o.draco.position_bits));
    HC_RETURN_IF_ERROR(ReadOptional(s, "draco_speed", sw, &o.draco.speed));
    if (queue < 1 || max_clients < 1) return InvalidArgumentError(sw + ": client_queue and max_ws_clients must be > 0");
    o.io_threads = io_threads;
    o.client_queue = static_cast<size_t>(queue);
    o.client_pub_hwm = hwm;
    o.max_ws_clients = static_cast<size_t>(max_clients);
  }
  if (auto st = o.Validate(); !st.ok()) return st.WithContext(config.source);
  return o;
}

std::string CalibrationToJson(const std::string& room, const std::vector<CameraCalibration>& cameras) {
  std::ostringstream j;
  j.precision(17);
  j << "{\"room\":\"" << JsonEscape(room) << "\",\"cameras\":[";
  for (size_t i = 0; i < cameras.size(); ++i) {
    const Camera& c = cameras[i].camera;
    if (i) j << ',';
    j << "{\"id\":\"" << JsonEscape(cameras[i].id) << "\",\"width\":" << c.width << ",\"height\":" << c.height
      << ",\"K\":[";
    for (int r = 0; r < 3; ++r)
      for (int col = 0; col < 3; ++col) j << (r || col ? "," : "") << c.K(r, col);
    j << "],\"R\":[";
    for (int r = 0; r < 3; ++r)
      for (int col = 0; col < 3; ++col) j << (r || col ? "," : "") << c.cam_from_world.rotation(r, col);
    j << "],\"t\":[" << c.cam_from_world.translation.x() << ',' << c.cam_from_world.translation.y() << ','
      << c.cam_from_world.translation.z() << "]}";
  }
  j << "]}";
  return j.str();
}

// ---------------------------------------------------------------------------
// Shared state

class WsSession;

struct Gateway::Impl {
  GatewayOptions options;
  std::unique_ptr<net::io_context> ioc;
  std::unique_ptr<tcp::acceptor> acceptor;
  std::vector<std::thread> io_threads;
  std::thread zmq_thread;
  std::atomic<bool> stopping{false};
  bool stopped = false;
  uint16_t port = 0;

  // ZeroMQ sockets (owned by the ZeroMQ thread once started).
  std::vector<std::pair<std::string, zmq::socket_t>> subs;  // stream name, SUB
  std::optional<zmq::socket_t> pub;
  std::string pub_endpoint;

  // Sessions: weak pointers, pruned on fan-out.
  std::mutex sessions_mutex;
  std::vector<std::weak_ptr<WsSession>> sessions;
  std::atomic<int> clients_by_encoding[3] = {0, 0, 0};

  // Hooks and served documents.
  std::mutex hooks_mutex;
  HttpHandler record_handler, control_handler;
  std::vector<StreamTap> taps;
  std::string calibration_json = "{\"room\":\"\",\"cameras\":[]}";
  std::string health_json = "{}";

  MetricsRegistry metrics;
  std::atomic<uint64_t> mesh_received{0}, track_received{0}, health_received{0}, calibration_received{0},
      malformed{0}, published{0}, ws_clients{0}, ws_accepted{0}, ws_sent{0}, ws_dropped{0}, encode_errors{0},
      mesh_gaps{0}, mesh_gap_frames{0};
  std::atomic<uint64_t> mesh_by_hull[3] = {};  // by proto::HullKind
  RateMeter mesh_rate, track_rate, health_rate, ws_send_rate;
  Histogram* ws_queue_wait = nullptr;     // enqueue → write complete, s
  Histogram* encode_seconds[3] = {};      // per encoding
  Histogram* published_to_gateway = nullptr;
  Histogram* trigger_to_gateway = nullptr;
  std::vector<std::pair<std::string, Histogram*>> stage_hist;  // per-stage deltas of mesh frames
  Counter* bytes_out[3] = {};

  void RegisterMetrics();
  void ZmqLoop();
  void HandleMessage(const std::string& stream, transport::Received message);
  void Broadcast(const OutgoingMessage& message, WsEncoding encoding, bool all_encodings);
  void Accept();
  std::vector<std::shared_ptr<WsSession>> LiveSessions();
};

// ---------------------------------------------------------------------------
// WebSocket session

class WsSession : public std::enable_shared_from_this<WsSession> {
 public:
  WsSession(tcp::socket&& socket, Gateway::Impl* gw, WsEncoding encoding)
      : ws_(std::move(socket)), gw_(gw), encoding_(encoding), queue_(gw->options.client_queue) {}
  ~WsSession() {
    if (counted_) {
      gw_->ws_clients.fetch_sub(1);
      gw_->clients_by_encoding[int(encoding_)].fetch_sub(1);
    }
  }

  void Run(http::request<http::string_body> request) {
    ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::server));
    ws_.set_option(websocket::stream_base::decorator(
        [](websocket::response_type& res) { res.set(http::field::server, "hullcast-gateway"); }));
    // Frames are written whole; no permessage-deflate (the payload is float
    // arrays or already-compressed Draco, deflate would cost CPU for little).
    ws_.auto_fragment(false);
    beast::get_lowest_layer(ws_).socket().set_option(tcp::no_delay(true));
    ws_.async_accept(request, beast::bind_front_handler(&WsSession::OnAccept, shared_from_this()));
  }

  // Any thread: hand the message to this session's strand.
  void Deliver(OutgoingMessage message) {
    net::post(ws_.get_executor(), [self = shared_from_this(), m = std::move(message)]() mutable {
      self->Enqueue(std::move(m));
    });
  }
  void Close() {
    net::post(ws_.get_executor(), [self = shared_from_this()] {
      beast::error_code ec;
      beast::get_lowest_layer(self->ws_).socket().close(ec);
    });
  }
  WsEncoding encoding() const { return encoding_; }
  bool open() const { return open_.load(); }
  size_t depth() const { return depth_.load(); }

 private:
  void OnAccept(beast::error_code ec) {
    if (ec) {
      Logger()->debug("websocket handshake failed: {}", ec.message());
      return;
    }
    counted_ = true;
    gw_->ws_clients.fetch_add(1);
    gw_->ws_accepted.fetch_add(1);
    gw_->clients_by_encoding[int(encoding_)].fetch_add(1);
    open_ = true;
    {
      std::lock_guard lock(gw_->sessions_mutex);
      gw_->sessions.push_back(weak_from_this());
    }
    // Greet with the current health so a new viewer fills its panel at once.
    std::string hello;
    {
      std::lock_guard lock(gw_->hooks_mutex);
      hello = "{\"type\":\"hello\",\"encoding\":\"" + std::string(WsEncodingName(encoding_)) +
              "\",\"version\":" + std::to_string(kWsVersion) + ",\"health\":" + gw_->health_json + "}";
    }
    Enqueue({std::make_shared<const std::string>(std::move(hello)), false, 0, MonotonicNanos()});
    DoRead();
  }

  void DoRead() {
    ws_.async_read(read_buffer_, beast::bind_front_handler(&WsSession::OnRead, shared_from_this()));
  }
  void OnRead(beast::error_code ec, size_t) {
    if (ec) {
      Shutdown();
      return;
    }
    // Clients send nothing the gateway needs (pings are handled by Beast);
    // the read keeps the close handshake and idle timeout working.
    read_buffer_.consume(read_buffer_.size());
    DoRead();
  }

  void Enqueue(OutgoingMessage message) {
    if (!open_) return;
    if (queue_.Push(std::move(message))) {
      gw_->ws_dropped.fetch_add(1);
    }
    depth_ = queue_.size();
    if (!writing_) DoWrite();
  }
  void DoWrite() {
    if (queue_.empty() || !open_) {
      writing_ = false;
      return;
    }
    writing_ = true;
    current_ = queue_.Pop();
    depth_ = queue_.size();
    ws_.binary(current_.binary);
    ws_.async_write(net::buffer(*current_.bytes),
                    beast::bind_front_handler(&WsSession::OnWrite, shared_from_this()));
  }
  void OnWrite(beast::error_code ec, size_t bytes) {
    if (ec) {
      Shutdown();
      return;
    }
    gw_->ws_sent.fetch_add(1);
    gw_->bytes_out[int(encoding_)]->Add(bytes);
    gw_->ws_queue_wait->Observe((MonotonicNanos() - current_.enqueued_mono_ns) * 1e-9);
    current_ = {};
    DoWrite();
  }
  void Shutdown() {
    open_ = false;
    writing_ = false;
    while (!queue_.empty()) queue_.Pop();
    depth_ = 0;
  }

  websocket::stream<beast::tcp_stream> ws_;
  Gateway::Impl* gw_;
  WsEncoding encoding_;
  BoundedClientQueue queue_;
  OutgoingMessage current_;
  beast::flat_buffer read_buffer_;
  bool writing_ = false;
  bool counted_ = false;
  std::atomic<bool> open_{false};
  std::atomic<size_t> depth_{0};
};

// ---------------------------------------------------------------------------
// HTTP session

class HttpSession : public std::enable_shared_from_this<HttpSession> {
 public:
  HttpSession(tcp::socket&& socket, Gateway::Impl* gw) : stream_(std::move(socket)), gw_(gw) {}
  void Run() {
    net::dispatch(stream_.get_executor(), beast::bind_front_handler(&HttpSession::DoRead, shared_from_this()));
  }

 private:
  void DoRead() {
    parser_.emplace();
    parser_->body_limit(gw_->options.max_request_body);
    stream_.expires_after(std::chrono::seconds(30));
    http::async_read(stream_, buffer_, *parser_, beast::bind_front_handler(&HttpSession::OnRead, shared_from_this()));
  }

  void OnRead(beast::error_code ec, size_t) {
    if (ec == http::error::end_of_stream) {
      stream_.socket().shutdown(tcp::socket::shutdown_send, ec);
      return;
    }
    if (ec) return;
    http::request<http::string_body> req = parser_->release();
    if (websocket::is_upgrade(req)) {
      if (PathOf(Sv(req.target())) != "/ws") return Send(Text(req, http::status::not_found, "text/plain", "no such websocket\n"));
      auto encoding = ParseWsEncoding(QueryValue(Sv(req.target()), "encoding"));
      if (!encoding.ok()) return Send(Text(req, http::status::bad_request, "text/plain", encoding.status().message() + "\n"));
      if (gw_->ws_clients.load() >= gw_->options.max_ws_clients)
        return Send(Text(req, http::status::service_unavailable, "text/plain", "too many clients\n"));
      stream_.expires_never();
      std::make_shared<WsSession>(stream_.release_socket(), gw_, encoding.value())->Run(std::move(req));
      return;
    }
    Handle(std::move(req));
  }

  static http::response<http::string_body> Text(const http::request<http::string_body>& req, http::status status,
                                                const std::string& type, std::string body) {
    http::response<http::string_body> res{status, req.version()};
    res.set(http::field::server, "hullcast-gateway");
    res.set(http::field::content_type, type);
    res.set(http::field::cache_control, "no-store");
    res.keep_alive(req.keep_alive());
    res.body() = std::move(body);
    res.prepare_payload();
    return res;
  }

  void Handle(http::request<http::string_body> req) {
    const std::string path(PathOf(Sv(req.target())));
    const bool get = req.method() == http::verb::get || req.method() == http::verb::head;
    if (get && path == "/metrics") {
      return Send(Text(req, http::status::ok, "text/plain; version=0.0.4; charset=utf-8", gw_->metrics.Render()));
    }
    if (get && (path == "/calibration.json" || path == "/health.json")) {
      std::string body;
      {
        std::lock_guard lock(gw_->hooks_mutex);
        body = path == "/health.json" ? gw_->health_json : gw_->calibration_json;
      }
      return Send(Text(req, http::status::ok, "application/json", std::move(body)));
    }
    if (get && path == "/api/status") return Send(Text(req, http::status::ok, "application/json", StatusJson()));
    if (path == "/api/record" || path == "/api/control") {
      if (req.method() != http::verb::post)
        return Send(Text(req, http::status::method_not_allowed, "application/json",
                         "{\"ok\":false,\"error\":\"use POST\"}"));
      HttpHandler handler;
      {
        std::lock_guard lock(gw_->hooks_mutex);
        handler = path == "/api/record" ? gw_->record_handler : gw_->control_handler;
      }
      if (!handler)
        return Send(Text(req, http::status::service_unavailable, "application/json",
                         NotAvailableJson(path == "/api/record" ? "recording" : "the control API")));
      HttpRequestInfo info{std::string(req.method_string()), std::string(req.target()), req.body()};
      auto request = std::make_shared<http::request<http::string_body>>(std::move(req));
      handler(info, [self = shared_from_this(), request](unsigned status, std::string body) {
        net::post(self->stream_.get_executor(), [self, request, status, body = std::move(body)]() mutable {
          self->Send(Text(*request, static_cast<http::status>(status), "application/json", std::move(body)));
        });
      });
      return;
    }
    if (!get) return Send(Text(req, http::status::method_not_allowed, "text/plain", "method not allowed\n"));
    return ServeFile(req, path);
  }

  void ServeFile(const http::request<http::string_body>& req, const std::string& path) {
    if (path.find("..") != std::string::npos || path.find('\\') != std::string::npos || path.empty() ||
        path[0] != '/')
      return Send(Text(req, http::status::bad_request, "text/plain", "bad path\n"));
    namespace fs = std::filesystem;
    const fs::path root = gw_->options.web_root.empty() ? fs::path(DefaultWebRoot()) : fs::path(gw_->options.web_root);
    fs::path file;
    const std::string vendor = "/vendor/three/";
    if (path.rfind(vendor, 0) == 0) {
      const std::string rest = path.substr(vendor.size());
      // Only the ES module build and the examples' modules, not all of node_modules.
      if (rest.rfind("build/", 0) != 0 && rest.rfind("examples/jsm/", 0) != 0)
        return Send(Text(req, http::status::not_found, "text/plain", "not found\n"));
      file = root / "node_modules" / "three" / rest;
    } else if (path.rfind("/node_modules", 0) == 0) {
      return Send(Text(req, http::status::not_found, "text/plain", "not found\n"));
    } else {
      file = root / (path == "/" ? std::string("index.html") : path.substr(1));
    }
    auto body = ReadWholeFile(file);
    if (!body.ok() || fs::is_directory(file))
      return Send(Text(req, http::status::not_found, "text/plain", "not found: " + path + "\n"));
    auto res = Text(req, http::status::ok, MimeType(file.string()), std::move(body).value());
    if (req.method() == http::verb::head) res.body().clear();
    Send(std::move(res));
  }

  std::string StatusJson() const {
    bool record_available;
    {
      std::lock_guard lock(gw_->hooks_mutex);
      record_available = static_cast<bool>(gw_->record_handler);
    }
    std::ostringstream j;
    j << "{\"mesh_received\":" << gw_->mesh_received << ",\"track_received\":" << gw_->track_received
      << ",\"health_received\":" << gw_->health_received << ",\"malformed\":" << gw_->malformed
      << ",\"published\":" << gw_->published << ",\"ws_clients\":" << gw_->ws_clients
      << ",\"ws_sent\":" << gw_->ws_sent << ",\"ws_dropped\":" << gw_->ws_dropped << ",\"client_pub\":\""
      << JsonEscape(gw_->pub_endpoint) << "\",\"record_available\":"
      << (record_available ? "true" : "false") << "}";
    return j.str();
  }

  void Send(http::response<http::string_body> res) {
    auto sp = std::make_shared<http::response<http::string_body>>(std::move(res));
    http::async_write(stream_, *sp, [self = shared_from_this(), sp](beast::error_code ec, size_t) {
      if (ec) return;
      if (!sp->keep_alive()) {
        beast::error_code ignored;
        self->stream_.socket().shutdown(tcp::socket::shutdown_send, ignored);
        return;
      }
      self->DoRead();
    });
  }

  beast::tcp_stream stream_;
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::string_body>> parser_;
  Gateway::Impl* gw_;
};

// ---------------------------------------------------------------------------
// Gateway::Impl

void Gateway::Impl::RegisterMetrics() {
  auto& m = metrics;
  struct Stream {
    const char* name;
    std::atomic<uint64_t>* received;
    RateMeter* rate;
  };
  for (const Stream& s : {Stream{"mesh", &mesh_received, &mesh_rate}, Stream{"track", &track_received, &track_rate},
                          Stream{"health", &health_received, &health_rate}}) {
    m.AddCallbackGauge("hullcast_gateway_stream_received_total", "Messages received per upstream stream.",
                       {{"stream", s.name}}, [r = s.received] { return double(r->load()); });
    m.AddCallbackGauge("hullcast_gateway_stream_fps", "Messages per second per upstream stream (2 s window).",
                       {{"stream", s.name}}, [r = s.rate] { return r->Rate(MonotonicNanos()); });
  }
  m.AddCallbackGauge("hullcast_gateway_malformed_total", "Upstream messages dropped as unparsable or invalid.", {},
                     [this] { return double(malformed.load()); });
  m.AddCallbackGauge("hullcast_gateway_published_total", "Messages re-published on client_pub.", {},
                     [this] { return double(published.load()); });
  m.AddCallbackGauge("hullcast_gateway_ws_clients", "Connected WebSocket clients.", {},
                     [this] { return double(ws_clients.load()); });
  m.AddCallbackGauge("hullcast_gateway_ws_sent_total", "Messages written to WebSocket clients.", {},
                     [this] { return double(ws_sent.load()); });
  m.AddCallbackGauge("hullcast_gateway_ws_dropped_total",
                     "Messages dropped by full WebSocket client queues (slow clients).", {},
                     [this] { return double(ws_dropped.load()); });
  m.AddCallbackGauge("hullcast_gateway_ws_queue_depth_max", "Deepest WebSocket client queue right now.", {}, [this] {
    size_t d = 0;
    for (auto& s : LiveSessions()) d = std::max(d, s->depth());
    return double(d);
  });
  m.AddCallbackGauge("hullcast_gateway_ws_queue_depth_sum", "Messages queued over all WebSocket clients.", {}, [this] {
    size_t d = 0;
    for (auto& s : LiveSessions()) d += s->depth();
    return double(d);
  });
  m.AddCallbackGauge("hullcast_gateway_encode_errors_total", "Mesh frames that could not be encoded.", {},
                     [this] { return double(encode_errors.load()); });
  m.AddCallbackGauge("hullcast_gateway_mesh_gap_frames_total",
                     "Mesh frames dropped upstream (recon), from MeshFrame.previous_frame_id.", {},
                     [this] { return double(mesh_gap_frames.load()); });
  for (auto [kind, name] : {std::pair{proto::HullKind::kClosed, "closed"}, std::pair{proto::HullKind::kNotClosed, "not_closed"},
                             std::pair{proto::HullKind::kEmpty, "empty"}}) {
    m.AddCallbackGauge("hullcast_gateway_mesh_frames_total",
                       "Mesh frames received by hull: closed and manifold, not closed or not manifold, or empty "
                       "(nothing in view, a valid result).",
                       {{"hull", name}}, [c = &mesh_by_hull[int(kind)]] { return double(c->load()); });
  }
  ws_queue_wait = m.GetHistogram("hullcast_gateway_ws_send_seconds",
                                 "Time from fan-out to the end of the WebSocket write, per client message.", {},
                                 LatencyBucketsSeconds());
  for (int e = 0; e < 3; ++e) {
    const char* name = WsEncodingName(static_cast<WsEncoding>(e));
    encode_seconds[e] = m.GetHistogram("hullcast_gateway_encode_seconds", "Time to encode one mesh frame.",
                                       {{"encoding", name}}, LatencyBucketsSeconds());
    bytes_out[e] = m.GetCounter("hullcast_gateway_ws_bytes_total", "Bytes written to WebSocket clients.",
                                {{"encoding", name}});
  }
  published_to_gateway = m.GetHistogram("hullcast_gateway_mesh_transport_seconds",
                                        "Mesh frame published (recon) to received (gateway).", {},
                                        LatencyBucketsSeconds());
  trigger_to_gateway = m.GetHistogram("hullcast_gateway_mesh_latency_seconds",
                                      "Mesh frame trigger to received by the gateway.", {}, LatencyBucketsSeconds());
  for (const char* stage : {"capture", "assembled", "recon", "published"}) {
    stage_hist.emplace_back(stage, m.GetHistogram("hullcast_stage_latency_seconds",
                                                  "Per-stage latency of mesh frames: time from the previous stage.",
                                                  {{"stage", stage}}, LatencyBucketsSeconds()));
  }
}

std::vector<std::shared_ptr<WsSession>> Gateway::Impl::LiveSessions() {
  std::vector<std::shared_ptr<WsSession>> out;
  std::lock_guard lock(sessions_mutex);
  size_t keep = 0;
  for (auto& w : sessions) {
    if (auto s = w.lock(); s && s->open()) {
      out.push_back(std::move(s));
      sessions[keep++] = w;
    }
  }
  sessions.resize(keep);
  return out;
}

void Gateway::Impl::Broadcast(const OutgoingMessage& message, WsEncoding encoding, bool all_encodings) {
  for (auto& s : LiveSessions())
    if (all_encodings || s->encoding() == encoding) s->Deliver(message);
}

void Gateway::Impl::HandleMessage(const std::string& stream, transport::Received message) {
  const int64_t received_wall = WallNanos();
  const int64_t now_mono = MonotonicNanos();
  const std::string& topic = message.topic;
  const std::string_view bytes = message.bytes();

  auto reject = [&](const Status& st) {
    const uint64_t n = malformed.fetch_add(1) + 1;
    // Log the first few and then every 100th: a garbage stream must not flood the log.
    if (n <= 5 || n % 100 == 0)
      Logger()->warn("dropping {} message on '{}' stream (topic '{}', {} bytes): {} [{} dropped so far]",
                     "malformed", stream, topic, bytes.size(), st.ToString(), n);
  };

  // Which message type: by topic (the DESIGN.md §2 topics); a topic the
  // gateway does not know is forwarded untouched only if it parses as the
  // stream's type.
  std::string kind = topic;
  if (kind != "mesh" && kind != "track" && kind != "health" && kind != "calibration") kind = stream;

  std::string health_text;
  if (kind == "mesh") {
    auto frame = proto::ParseMessage<proto::v1::MeshFrame>(bytes);
    if (!frame.ok()) return reject(frame.status());
    if (auto st = proto::ValidateMeshGeometry(frame.value()); !st.ok()) return reject(st);
    mesh_received.fetch_add(1);
    mesh_by_hull[int(proto::ClassifyHull(frame.value()))].fetch_add(1);
    mesh_rate.Tick(now_mono);
    const auto& t = frame.value().times();
    if (t.published_wall_ns() > 0) published_to_gateway->Observe((received_wall - t.published_wall_ns()) * 1e-9);
    if (t.trigger_wall_ns() > 0) trigger_to_gateway->Observe((received_wall - t.trigger_wall_ns()) * 1e-9);
    const int64_t chain[] = {t.trigger_wall_ns(), t.capture_wall_ns(), t.assembled_wall_ns(), t.recon_end_wall_ns(),
                             t.published_wall_ns()};
    for (size_t i = 1; i < 5; ++i)
      if (chain[i] > 0 && chain[i - 1] > 0) stage_hist[i - 1].second->Observe((chain[i] - chain[i - 1]) * 1e-9);

    // Re-publish first: native clients should not wait for browser encoding.
    std::vector<StreamTap> taps_copy;
    {
      std::lock_guard lock(hooks_mutex);
      taps_copy = taps;
    }
    for (auto& tap : taps_copy) tap(topic, bytes);
    if (pub) {
      if (transport::SendBytes(*pub, "mesh", bytes).ok()) published.fetch_add(1);
    }

    // Gap notice: the room dropped the frames between the previous one and
    // this; clients hear it before the frame (a client's own losses show as
    // id gaps without a notice).
    const auto& f = frame.value();
    if (f.has_previous_frame_id() && f.frame_id() > f.previous_frame_id() + 1) {
      const uint64_t missing = f.frame_id() - f.previous_frame_id() - 1;
      mesh_gaps.fetch_add(1);
      mesh_gap_frames.fetch_add(missing);
      if (ws_clients.load() > 0) {
        std::string notice = "{\"type\":\"gap\",\"frame_id\":" + std::to_string(f.frame_id()) +
                             ",\"previous_frame_id\":" + std::to_string(f.previous_frame_id()) +
                             ",\"missing\":" + std::to_string(missing) + "}";
        Broadcast({std::make_shared<const std::string>(std::move(notice)), false, 0, MonotonicNanos()},
                  WsEncoding::kRaw, true);
      }
    }

    WsStamps stamps = StampsFromTimes(t);
    stamps[int(WsStamp::kGatewayReceived)] = received_wall;
    for (int e = 0; e < 3; ++e) {
      if (clients_by_encoding[e].load() == 0) continue;
      const auto encoding = static_cast<WsEncoding>(e);
      Stopwatch sw;
      Result<std::string> encoded = encoding == WsEncoding::kRaw     ? EncodeWsMesh(frame.value(), stamps)
                                    : encoding == WsEncoding::kDraco ? EncodeWsMeshDraco(frame.value(), stamps, options.draco)
                                                                     : EncodeJsonMesh(frame.value(), stamps);
      if (!encoded.ok()) {
        encode_errors.fetch_add(1);
        Logger()->warn("frame {}: {} encoding failed: {}", frame.value().frame_id(), WsEncodingName(encoding),
                       encoded.status().ToString());
        continue;
      }
      encode_seconds[e]->Observe(sw.ElapsedMs() * 1e-3);
      std::string data = std::move(encoded).value();
      if (encoding != WsEncoding::kJson) PatchStamp(&data, WsStamp::kGatewaySent, WallNanos());
      Broadcast({std::make_shared<const std::string>(std::move(data)), encoding != WsEncoding::kJson,
                 frame.value().frame_id(), MonotonicNanos()},
                encoding, false);
    }
    return;
  }
  if (kind == "track") {
    auto frame = proto::ParseAndValidate<proto::v1::TrackFrame>(bytes);
    if (!frame.ok()) return reject(frame.status());
    track_received.fetch_add(1);
    track_rate.Tick(now_mono);
    {
      std::lock_guard lock(hooks_mutex);
      for (auto& tap : taps) tap(topic, bytes);
    }
    if (pub && transport::SendBytes(*pub, "track", bytes).ok()) published.fetch_add(1);
    auto encoded = EncodeWsTrack(frame.value(), received_wall);
    if (!encoded.ok()) return reject(encoded.status());
    Broadcast({std::make_shared<const std::string>(std::move(encoded).value()), true, frame.value().frame_id(),
               MonotonicNanos()},
              WsEncoding::kRaw, true);
    return;
  }
  if (kind == "health") {
    auto health = proto::ParseAndValidate<proto::v1::Health>(bytes);
    if (!health.ok()) return reject(health.status());
    health_received.fetch_add(1);
    health_rate.Tick(now_mono);
    // Upstream counters become gauges, so one /metrics scrape shows the room.
    for (const auto& st : health.value().stages()) {
      const Labels l = {{"source", health.value().source()}, {"stage", st.stage()}};
      metrics.GetGauge("hullcast_stage_dropped", "Dropped count reported by a stage's Health.", l)->Set(st.dropped());
      metrics.GetGauge("hullcast_stage_processed", "Processed count reported by a stage's Health.", l)
          ->Set(st.processed());
      metrics.GetGauge("hullcast_stage_latency_ms", "Recent mean latency reported by a stage's Health.", l)
          ->Set(st.latency_ms());
    }
    for (const auto& cam : health.value().cameras())
      metrics.GetGauge("hullcast_camera_up", "1 when the camera delivers frames.", {{"camera", cam.id()}})
          ->Set(cam.up() ? 1 : 0);
    auto json = EncodeHealthJson(health.value());
    if (!json.ok()) return reject(json.status());
    {
      std::lock_guard lock(hooks_mutex);
      health_json = json.value().substr(std::string("{\"type\":\"health\",\"health\":").size(),
                                        json.value().size() - std::string("{\"type\":\"health\",\"health\":").size() - 1);
      for (auto& tap : taps) tap(topic, bytes);
    }
    if (pub && transport::SendBytes(*pub, "health", bytes).ok()) published.fetch_add(1);
    Broadcast({std::make_shared<const std::string>(std::move(json).value()), false, 0, MonotonicNanos()},
              WsEncoding::kRaw, true);
    return;
  }
  if (kind == "calibration") {
    auto calibration = proto::ParseAndValidate<proto::v1::Calibration>(bytes);
    if (!calibration.ok()) return reject(calibration.status());
    auto cameras = proto::CamerasFromCalibration(calibration.value());
    if (!cameras.ok()) return reject(cameras.status());
    std::vector<CameraCalibration> list;
    for (int i = 0; i < calibration.value().cameras_size() && i < int(cameras.value().size()); ++i)
      list.push_back({calibration.value().cameras(i).id(), cameras.value()[i]});
    calibration_received.fetch_add(1);
    {
      std::lock_guard lock(hooks_mutex);
      calibration_json = CalibrationToJson(calibration.value().room(), list);
      for (auto& tap : taps) tap(topic, bytes);
    }
    if (pub && transport::SendBytes(*pub, "calibration", bytes).ok()) published.fetch_add(1);
    Broadcast({std::make_shared<const std::string>("{\"type\":\"calibration\"}"), false, 0, MonotonicNanos()},
              WsEncoding::kRaw, true);
    return;
  }
}

void Gateway::Impl::ZmqLoop() {
  std::vector<zmq::pollitem_t> items;
  for (auto& [name, socket] : subs) items.push_back({socket.handle(), 0, ZMQ_POLLIN, 0});
  while (!stopping.load()) {
    try {
      zmq::poll(items.data(), items.size(), std::chrono::milliseconds(50));
    } catch (const zmq::error_t& e) {
      if (e.num() == EINTR) continue;
      Logger()->error("gateway poll: {}", e.what());
      break;
    }
    for (size_t i = 0; i < items.size(); ++i) {
      if (!(items[i].revents & ZMQ_POLLIN)) continue;
      // Drain what is queued so one busy stream cannot starve another for
      // longer than its backlog (bounded by the SUB high-water mark).
      for (int n = 0; n < 64; ++n) {
        auto r = transport::TryReceive(subs[i].second);
        if (!r.ok()) {
          malformed.fetch_add(1);
          Logger()->warn("{} stream: {}", subs[i].first, r.status().ToString());
          continue;
        }
        if (!r.value().has_value()) break;
        HandleMessage(subs[i].first, std::move(*r.value()));
      }
    }
  }
}

void Gateway::Impl::Accept() {
  acceptor->async_accept(net::make_strand(*ioc), [this](beast::error_code ec, tcp::socket socket) {
    if (ec) {
      if (ec == net::error::operation_aborted || stopping) return;
      Logger()->warn("accept: {}", ec.message());
    } else {
      std::make_shared<HttpSession>(std::move(socket), this)->Run();
    }
    if (!stopping) Accept();
  });
}

// ---------------------------------------------------------------------------
// Gateway

Gateway::Gateway(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Gateway::~Gateway() { Stop(); }

Result<std::unique_ptr<Gateway>> Gateway::Start(GatewayOptions options) {
  HC_RETURN_IF_ERROR(options.Validate());
  auto impl = std::make_unique<Impl>();
  impl->options = std::move(options);
  const GatewayOptions& o = impl->options;
  transport::RouteProtobufLogs();

  for (auto [name, endpoint] : {std::pair<std::string, std::string>{"mesh", o.mesh_endpoint},
                                {"track", o.track_endpoint}, {"health", o.health_endpoint}}) {
    if (endpoint.empty()) continue;
    HC_ASSIGN_OR_RETURN(auto ep, transport::Endpoint::Parse(endpoint, transport::Attach::kConnect));
    transport::SocketOptions so;
    so.recv_hwm = 64;
    auto socket = transport::MakeSocket(zmq::socket_type::sub, ep, so);
    if (!socket.ok()) return socket.status().WithContext("gateway " + name + " stream");
    impl->subs.emplace_back(name, std::move(socket).value());
  }
  if (!o.client_pub.empty()) {
    HC_ASSIGN_OR_RETURN(auto ep, transport::Endpoint::Parse(o.client_pub, transport::Attach::kBind));
    transport::SocketOptions so;
    so.send_hwm = o.client_pub_hwm;
    auto socket = transport::MakeSocket(zmq::socket_type::pub, ep, so);
    if (!socket.ok()) return socket.status().WithContext("gateway client_pub");
    impl->pub_endpoint = ep.attach == transport::Attach::kBind ? transport::LastEndpoint(socket.value()) : ep.address;
    impl->pub.emplace(std::move(socket).value());
  }

  impl->ioc = std::make_unique<net::io_context>(o.io_threads);
  try {
    const auto address = net::ip::make_address(o.http_address);
    impl->acceptor = std::make_unique<tcp::acceptor>(net::make_strand(*impl->ioc));
    tcp::endpoint endpoint(address, o.http_port);
    impl->acceptor->open(endpoint.protocol());
    impl->acceptor->set_option(net::socket_base::reuse_address(true));
    impl->acceptor->bind(endpoint);
    impl->acceptor->listen(net::socket_base::max_listen_connections);
    impl->port = impl->acceptor->local_endpoint().port();
  } catch (const boost::system::system_error& e) {
    return UnavailableError("gateway: cannot listen on " + o.http_address + ":" + std::to_string(o.http_port) + ": " +
                            e.code().message());
  }
  impl->RegisterMetrics();
  impl->Accept();
  Impl* raw = impl.get();
  for (int i = 0; i < o.io_threads; ++i) impl->io_threads.emplace_back([raw] { raw->ioc->run(); });
  impl->zmq_thread = std::thread([raw] { raw->ZmqLoop(); });
  Logger()->info("gateway: viewer http://{}:{}/ ; native clients on {} ; streams mesh={} track={} health={}",
                 o.http_address, raw->port, raw->pub_endpoint.empty() ? "(none)" : raw->pub_endpoint,
                 o.mesh_endpoint, o.track_endpoint, o.health_endpoint);
  return std::unique_ptr<Gateway>(new Gateway(std::move(impl)));
}

void Gateway::Stop() {
  if (!impl_ || impl_->stopped) return;
  impl_->stopping = true;
  if (impl_->zmq_thread.joinable()) impl_->zmq_thread.join();
  net::post(*impl_->ioc, [this] {
    beast::error_code ec;
    impl_->acceptor->close(ec);
  });
  for (auto& s : impl_->LiveSessions()) s->Close();
  impl_->ioc->stop();
  for (auto& t : impl_->io_threads) t.join();
  impl_->io_threads.clear();
  // Destroy pending handlers (and the sessions they hold) while the rest of
  // Impl is still alive.
  impl_->acceptor.reset();
  impl_->ioc.reset();
  impl_->subs.clear();
  impl_->pub.reset();
  impl_->stopped = true;
}

uint16_t Gateway::http_port() const { return impl_->port; }
std::string Gateway::url() const {
  const std::string host = impl_->options.http_address == "0.0.0.0" ? "127.0.0.1" : impl_->options.http_address;
  return "http://" + host + ":" + std::to_string(impl_->port) + "/";
}
std::string Gateway::client_pub_endpoint() const { return impl_->pub_endpoint; }
MetricsRegistry& Gateway::metrics() { return impl_->metrics; }
const GatewayOptions& Gateway::options() const { return impl_->options; }

GatewayCounters Gateway::counters() const {
  GatewayCounters c;
  c.mesh_received = impl_->mesh_received;
  c.track_received = impl_->track_received;
  c.health_received = impl_->health_received;
  c.calibration_received = impl_->calibration_received;
  c.malformed = impl_->malformed;
  c.published = impl_->published;
  c.ws_clients = impl_->ws_clients;
  c.ws_accepted = impl_->ws_accepted;
  c.ws_sent = impl_->ws_sent;
  c.ws_dropped = impl_->ws_dropped;
  c.encode_errors = impl_->encode_errors;
  c.mesh_gaps = impl_->mesh_gaps;
  c.mesh_gap_frames = impl_->mesh_gap_frames;
  c.mesh_not_closed = impl_->mesh_by_hull[int(proto::HullKind::kNotClosed)];
  c.mesh_empty = impl_->mesh_by_hull[int(proto::HullKind::kEmpty)];
  return c;
}

void Gateway::SetRecordHandler(HttpHandler handler) {
  std::lock_guard lock(impl_->hooks_mutex);
  impl_->record_handler = std::move(handler);
}
void Gateway::SetControlHandler(HttpHandler handler) {
  std::lock_guard lock(impl_->hooks_mutex);
  impl_->control_handler = std::move(handler);
}
void Gateway::AddStreamTap(StreamTap tap) {
  std::lock_guard lock(impl_->hooks_mutex);
  impl_->taps.push_back(std::move(tap));
}
void Gateway::SetCalibration(const std::string& room, const std::vector<CameraCalibration>& cameras) {
  std::string json = CalibrationToJson(room, cameras);
  std::lock_guard lock(impl_->hooks_mutex);
  impl_->calibration_json = std::move(json);
}
Status Gateway::SetCalibrationFromFile(const std::string& room, const std::string& path) {
  if (path.empty()) return Status::Ok();
  HC_ASSIGN_OR_RETURN(auto cameras, ReadCalibration(path));
  SetCalibration(room, cameras);
  return Status::Ok();
}

}  // namespace hullcast::server
