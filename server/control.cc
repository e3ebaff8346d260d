#include "server/control.h"

#include <mutex>
#include <optional>

#include <zmq.hpp>

#include "core/clock.h"
#include "core/log.h"
#include "core/transport.h"
#include "proto/messages.h"

namespace hullcast::server {

Status ControlOptions::Validate() const {
  if (control_endpoint.empty()) return InvalidArgumentError("control: control_endpoint is empty");
  if (capture_command_endpoint.empty()) return InvalidArgumentError("control: capture_command_endpoint is empty");
  return writer.Validate();
}

ControlOptions ControlOptions::FromConfig(const StudioConfig& config) {
  ControlOptions o;
  o.control_endpoint = config.endpoints.control;
  o.token = config.security.control_token;
  o.health_endpoint = config.endpoints.health_pub;
  o.mesh_endpoint = config.endpoints.mesh_pub;
  o.track_endpoint = config.endpoints.track_pub;
  o.record_health_endpoint = config.endpoints.health_pub;
  o.capture_command_endpoint = config.endpoints.capture_control;
  return o;
}

struct ControlServer::Impl {
  std::optional<zmq::socket_t> router, health, commands;
  std::map<std::string, v1::CameraHealth> cameras;  // latest per camera id
  ControlCounters counters;
  mutable std::mutex mu;  // counters (read from other threads)
  // The running recording, if any.
  std::unique_ptr<Recorder> recorder;
  std::unique_ptr<std::atomic<bool>> recorder_stop;
  std::thread recorder_thread;
  Status recorder_status;
  std::string recording_path;
};

ControlServer::ControlServer(ControlOptions options) : options_(std::move(options)), impl_(std::make_unique<Impl>()) {}

ControlServer::~ControlServer() {
  v1::RecordingStatus s;
  StopRecording(&s);
}

Status ControlServer::Open() {
  HC_RETURN_IF_ERROR(options_.Validate());
  auto bind = [](const std::string& spec, zmq::socket_type type, std::optional<zmq::socket_t>* out) -> Status {
    HC_ASSIGN_OR_RETURN(transport::Endpoint ep, transport::Endpoint::Parse(spec, transport::Attach::kBind));
    HC_ASSIGN_OR_RETURN(zmq::socket_t s, transport::MakeSocket(type, ep, {}));
    out->emplace(std::move(s));
    return Status::Ok();
  };
  HC_RETURN_IF_ERROR(bind(options_.control_endpoint, zmq::socket_type::router, &impl_->router));
  HC_RETURN_IF_ERROR(bind(options_.capture_command_endpoint, zmq::socket_type::pub, &impl_->commands));
  if (!options_.health_endpoint.empty()) {
    HC_ASSIGN_OR_RETURN(transport::Endpoint ep,
                        transport::Endpoint::Parse(options_.health_endpoint, transport::Attach::kConnect));
    ep.attach = transport::Attach::kConnect;
    HC_ASSIGN_OR_RETURN(zmq::socket_t s, transport::MakeSocket(zmq::socket_type::sub, ep, {}));
    impl_->health.emplace(std::move(s));
  }
  if (options_.token.empty()) Log("server")->warn("control: no security.control_token configured; every request is refused");
  return Status::Ok();
}

std::string ControlServer::control_endpoint() const {
  return impl_->router ? transport::LastEndpoint(*impl_->router) : std::string();
}
std::string ControlServer::capture_command_endpoint() const {
  return impl_->commands ? transport::LastEndpoint(*impl_->commands) : std::string();
}

ControlCounters ControlServer::counters() const {
  std::lock_guard<std::mutex> l(impl_->mu);
  return impl_->counters;
}

v1::ControlReply ControlServer::Error(uint64_t request_id, const Status& s) {
  v1::ControlReply r;
  r.set_schema_version(proto::kSchemaVersion);
  r.set_request_id(request_id);
  r.set_ok(false);
  r.set_status_code(static_cast<uint32_t>(s.code()));
  r.set_error(s.message().empty() ? StatusCodeName(s.code()) : s.message());
  return r;
}

void ControlServer::StopRecording(v1::RecordingStatus* status) {
  if (!impl_->recorder) return;
  *impl_->recorder_stop = true;
  if (impl_->recorder_thread.joinable()) impl_->recorder_thread.join();
  status->set_path(impl_->recording_path);
  status->set_active(false);
  status->set_messages(impl_->recorder->summary().recorded);
  status->set_bytes(impl_->recorder->summary().bytes);
  impl_->recorder.reset();
}

namespace {
// Token comparison whose time does not depend on where the strings differ.
bool TokenMatches(const std::string& expected, const std::string& got) {
  if (expected.empty()) return false;
  unsigned char diff = expected.size() != got.size();
  for (size_t i = 0; i < expected.size(); ++i) diff |= expected[i] ^ (i < got.size() ? got[i] : 0);
  return diff == 0;
}
}  // namespace

v1::ControlReply ControlServer::Handle(std::string_view bytes) {
  auto log = Log("server");
  auto count = [&](uint64_t ControlCounters::*field) {
    std::lock_guard<std::mutex> l(impl_->mu);
    ++impl_->counters.requests;
    ++(impl_->counters.*field);
  };
  auto request = proto::ParseMessage<v1::ControlRequest>(bytes);
  if (!request.ok()) {
    count(&ControlCounters::malformed);
    log->warn("control: malformed request ({} bytes): {}", bytes.size(), request.status().ToString());
    return Error(0, request.status());
  }
  const uint64_t id = request->request_id();
  // Token before anything else: an unauthenticated peer learns nothing from
  // validation errors.
  if (!TokenMatches(options_.token, request->token())) {
    count(&ControlCounters::refused);
    log->warn("control: request {} refused: wrong or missing token", id);
    return Error(id, PermissionDeniedError("wrong or missing control token"));
  }
  if (Status v = proto::Validate(*request); !v.ok()) {
    count(&ControlCounters::malformed);
    log->warn("control: request {} invalid: {}", id, v.ToString());
    return Error(id, v);
  }
  v1::ControlReply reply;
  reply.set_schema_version(proto::kSchemaVersion);
  reply.set_request_id(id);
  reply.set_ok(true);
  Status result = Status::Ok();
  auto forward = [&](const std::string& topic) {
    v1::ControlRequest f = *request;
    f.clear_token();  // the capture side is behind the server; the token stays here
    result = transport::Send(*impl_->commands, topic, f);
    if (result.ok()) {
      std::lock_guard<std::mutex> l(impl_->mu);
      ++impl_->counters.forwarded;
    }
  };
  switch (request->command_case()) {
    case v1::ControlRequest::kStartRecording: {
      if (impl_->recorder) {
        result = FailedPreconditionError("already recording into " + impl_->recording_path);
        break;
      }
      RecorderOptions ro;
      ro.mesh_endpoint = options_.mesh_endpoint;
      ro.track_endpoint = options_.track_endpoint;
      ro.health_endpoint = options_.record_health_endpoint;
      ro.out_dir = request->start_recording().path();
      ro.writer = options_.writer;
      // Fail now (reply with the error) rather than in the thread.
      if ((result = ro.Validate()).ok() && RecordingReader::Open(ro.out_dir).ok())
        result = FailedPreconditionError("a recording already exists in " + ro.out_dir);
      if (!result.ok()) break;
      impl_->recorder = std::make_unique<Recorder>(ro);
      impl_->recorder_stop = std::make_unique<std::atomic<bool>>(false);
      impl_->recording_path = ro.out_dir;
      impl_->recorder_thread = std::thread([this] {
        Status s = impl_->recorder->Run(*impl_->recorder_stop);
        if (!s.ok()) Log("server")->error("control: recording {} ended: {}", impl_->recording_path, s.ToString());
        impl_->recorder_status = s;
      });
      auto* st = reply.mutable_recording();
      st->set_path(ro.out_dir);
      st->set_active(true);
      log->info("control: request {}: recording into {}", id, ro.out_dir);
      break;
    }
    case v1::ControlRequest::kStopRecording: {
      if (!impl_->recorder) {
        result = FailedPreconditionError("not recording");
        break;
      }
      StopRecording(reply.mutable_recording());
      if (!impl_->recorder_status.ok()) result = impl_->recorder_status;
      log->info("control: request {}: recording {} stopped ({} messages)", id, reply.recording().path(),
                reply.recording().messages());
      break;
    }
    case v1::ControlRequest::kListCameras: {
      auto* list = reply.mutable_cameras();
      for (const auto& [cam, h] : impl_->cameras) *list->add_health() = h;
      break;
    }
    case v1::ControlRequest::kLearnBackground:
      forward("control.all");
      break;
    case v1::ControlRequest::kSetExposure:
    case v1::ControlRequest::kSetGain:
      // The camera interface (capture/camera_device.h) applies exposure and
      // gain in Configure, before acquisition starts; nothing changes them on
      // a running camera. Saying so beats a reply of "forwarded" for a
      // command that no capture daemon would apply.
      result = FailedPreconditionError(
          std::string(request->has_set_exposure() ? "set_exposure" : "set_gain") +
          " is not supported at run time: set capture.camera." +
          (request->has_set_exposure() ? "exposure_us" : "gain_db") + " in the studio config and restart capture");
      break;
    case v1::ControlRequest::COMMAND_NOT_SET:
      result = InvalidArgumentError("no command");  // Validate refuses this already
      break;
  }
  if (!result.ok()) {
    count(&ControlCounters::failed);
    log->warn("control: request {} failed: {}", id, result.ToString());
    return Error(id, result);
  }
  count(&ControlCounters::ok);
  return reply;
}

Status ControlServer::Run(const std::atomic<bool>& stop) {
  if (!impl_->router) return FailedPreconditionError("control: Open() first");
  auto log = Log("server");
  std::vector<zmq::pollitem_t> items = {{impl_->router->handle(), 0, ZMQ_POLLIN, 0}};
  if (impl_->health) items.push_back({impl_->health->handle(), 0, ZMQ_POLLIN, 0});
  while (!stop.load()) {
    try {
      zmq::poll(items.data(), items.size(), std::chrono::milliseconds(50));
    } catch (const zmq::error_t& e) {
      if (e.num() == EINTR) continue;
      return UnavailableError(std::string("control poll: ") + e.what());
    }
    if (items.size() > 1 && (items[1].revents & ZMQ_POLLIN)) {
      for (int n = 0; n < 1000; ++n) {
        auto m = transport::TryReceive(*impl_->health);
        if (!m.ok()) continue;  // wrong frame count: dropped
        if (!m->has_value()) break;
        auto h = proto::ParseMessage<v1::Health>((*m)->bytes());
        std::lock_guard<std::mutex> l(impl_->mu);
        ++impl_->counters.health_messages;
        if (!h.ok()) continue;
        for (const auto& c : h->cameras())
          if (!c.id().empty()) impl_->cameras[c.id()] = c;
      }
    }
    if (!(items[0].revents & ZMQ_POLLIN)) continue;
    for (int n = 0; n < 100; ++n) {
      auto frames = transport::ReceiveFrames(*impl_->router, Deadline(std::chrono::nanoseconds(0)));
      if (!frames.ok()) {
        if (frames.status().code() == StatusCode::kUnavailable) return frames.status();
        break;  // nothing more queued
      }
      std::vector<zmq::message_t>& f = *frames;
      // [identity, payload] from DEALER, [identity, empty, payload] from REQ.
      std::vector<zmq::message_t> reply;
      v1::ControlReply r;
      if (f.size() == 2 || (f.size() == 3 && f[1].size() == 0)) {
        r = Handle(std::string_view(static_cast<const char*>(f.back().data()), f.back().size()));
      } else {
        {
          std::lock_guard<std::mutex> l(impl_->mu);
          ++impl_->counters.requests;
          ++impl_->counters.malformed;
        }
        log->warn("control: request with {} frames refused", f.size());
        r = Error(0, InvalidArgumentError("control request must be [payload] (DEALER) or [empty, payload] (REQ)"));
        if (f.size() < 2) continue;  // no envelope to answer to
      }
      reply.push_back(std::move(f[0]));
      if (f.size() == 3 && f[1].size() == 0) reply.emplace_back();
      auto payload = transport::SerializeToFrame(r);
      if (!payload.ok()) continue;
      reply.push_back(std::move(*payload));
      if (Status s = transport::SendFrames(*impl_->router, reply); !s.ok())
        log->warn("control: reply not sent: {}", s.ToString());
    }
  }
  return Status::Ok();
}

}  // namespace hullcast::server
