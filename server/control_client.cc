#include "server/control_client.h"

#include <google/protobuf/util/json_util.h>

#include <optional>

#include <zmq.hpp>

#include "core/clock.h"
#include "core/log.h"
#include "core/transport.h"
#include "proto/messages.h"
#include "server/ws_frame.h"

namespace hullcast::server {

Status ControlClientOptions::Validate() const {
  if (endpoint.empty()) return InvalidArgumentError("control client: endpoint is empty");
  if (timeout.count() <= 0) return InvalidArgumentError("control client: timeout must be > 0");
  if (max_pending == 0) return InvalidArgumentError("control client: max_pending must be > 0");
  return Status::Ok();
}

ControlClient::ControlClient(ControlClientOptions options) : options_(std::move(options)) {}

ControlClient::~ControlClient() {
  {
    std::lock_guard lock(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
  for (auto& [request, done] : queue_) done(UnavailableError("control client stopped"));
}

Status ControlClient::Start() {
  HC_RETURN_IF_ERROR(options_.Validate());
  if (thread_.joinable()) return FailedPreconditionError("control client already started");
  // Parse here so a bad endpoint is an error of Start, not of every call.
  HC_RETURN_IF_ERROR(transport::Endpoint::Parse(options_.endpoint, transport::Attach::kConnect).status());
  thread_ = std::thread([this] { Loop(); });
  return Status::Ok();
}

void ControlClient::CallAsync(v1::ControlRequest request, Callback done) {
  std::unique_lock lock(mu_);
  if (stop_ || !thread_.joinable()) {
    lock.unlock();
    return done(UnavailableError("control client is not running"));
  }
  if (queue_.size() >= options_.max_pending) {
    lock.unlock();
    return done(UnavailableError("control client: too many pending requests"));
  }
  request.set_schema_version(proto::kSchemaVersion);
  request.set_token(options_.token);
  request.set_request_id(++next_id_);
  queue_.emplace_back(std::move(request), std::move(done));
  lock.unlock();
  cv_.notify_one();
}

Result<v1::ControlReply> ControlClient::Call(v1::ControlRequest request) {
  std::mutex m;
  std::condition_variable cv;
  std::optional<Result<v1::ControlReply>> out;
  CallAsync(std::move(request), [&](Result<v1::ControlReply> r) {
    std::lock_guard lock(m);
    out.emplace(std::move(r));
    cv.notify_one();
  });
  std::unique_lock lock(m);
  cv.wait(lock, [&] { return out.has_value(); });
  return std::move(*out);
}

void ControlClient::Loop() {
  auto log = Log("server");
  std::optional<zmq::socket_t> socket;
  auto connect = [&]() -> Status {
    HC_ASSIGN_OR_RETURN(transport::Endpoint ep,
                        transport::Endpoint::Parse(options_.endpoint, transport::Attach::kConnect));
    ep.attach = transport::Attach::kConnect;
    HC_ASSIGN_OR_RETURN(zmq::socket_t s, transport::MakeSocket(zmq::socket_type::dealer, ep, {}));
    s.set(zmq::sockopt::linger, 0);
    socket.emplace(std::move(s));
    return Status::Ok();
  };
  Status connected = connect();
  if (!connected.ok()) log->error("control client: {}", connected.ToString());
  for (;;) {
    std::pair<v1::ControlRequest, Callback> item;
    {
      std::unique_lock lock(mu_);
      cv_.wait(lock, [&] { return stop_ || !queue_.empty(); });
      if (stop_) return;
      item = std::move(queue_.front());
      queue_.pop_front();
    }
    auto& [request, done] = item;
    if (!socket) {
      done(UnavailableError("control client: " + connected.message()));
      continue;
    }
    Result<v1::ControlReply> result = DeadlineExceededError("control API did not answer within " +
                                                            std::to_string(options_.timeout.count()) + " ms");
    std::vector<zmq::message_t> frames;
    auto payload = transport::SerializeToFrame(request);
    Status sent = payload.ok() ? Status::Ok() : payload.status();
    if (payload.ok()) {
      frames.push_back(std::move(payload).value());
      sent = transport::SendFrames(*socket, frames);
    }
    if (!sent.ok()) {
      result = sent;
    } else {
      const Deadline deadline(options_.timeout);
      while (!deadline.Expired()) {
        auto frames = transport::ReceiveFrames(*socket, deadline);
        if (!frames.ok()) break;  // deadline (or socket closed): the error stays
        if (frames->size() != 1) continue;  // not a DEALER reply: ignore
        auto reply = proto::ParseMessage<v1::ControlReply>(
            std::string_view(static_cast<const char*>(frames->front().data()), frames->front().size()));
        if (!reply.ok()) {
          result = reply.status();
          break;
        }
        // A late reply to an earlier (timed-out) request: skip it. Id 0 is an
        // error reply to bytes the server could not parse.
        if (reply->request_id() != request.request_id() && reply->request_id() != 0) continue;
        result = std::move(reply).value();
        break;
      }
    }
    if (!result.ok() && result.status().code() == StatusCode::kDeadlineExceeded) {
      // The reply may still come; a fresh socket keeps it from being mistaken
      // for the answer to the next request.
      log->warn("control client: {}", result.status().ToString());
      socket.reset();
      connected = connect();
    }
    done(std::move(result));
  }
}

// ---------------------------------------------------------------------------
// HTTP mapping

namespace {

// Reader of one string field of the small /api/record body
// ({"action": "...", "path": "..."}, keys in any order). The body is not a
// protobuf message, and two keys do not justify a JSON library.
Result<std::string> JsonStringField(const std::string& body, const std::string& key, bool required) {
  const std::string quoted = "\"" + key + "\"";
  size_t at = body.find(quoted);
  if (at == std::string::npos) {
    if (required) return InvalidArgumentError("missing \"" + key + "\"");
    return std::string();
  }
  at = body.find(':', at + quoted.size());
  if (at == std::string::npos) return InvalidArgumentError("\"" + key + "\": expected a value");
  at = body.find_first_not_of(" \t\r\n", at + 1);
  if (at == std::string::npos || body[at] != '"') return InvalidArgumentError("\"" + key + "\": expected a string");
  std::string out;
  for (size_t i = at + 1; i < body.size(); ++i) {
    const char c = body[i];
    if (c == '"') return out;
    if (c == '\\') {
      if (++i >= body.size()) break;
      const char e = body[i];
      if (e == 'n') out += '\n';
      else if (e == 't') out += '\t';
      else if (e == '"' || e == '\\' || e == '/') out += e;
      else return InvalidArgumentError("\"" + key + "\": unsupported escape");
      continue;
    }
    if (static_cast<unsigned char>(c) < 0x20) return InvalidArgumentError("\"" + key + "\": control character");
    out += c;
  }
  return InvalidArgumentError("\"" + key + "\": unterminated string");
}

unsigned HttpStatusFor(StatusCode code) {
  switch (code) {
    case StatusCode::kOk: return 200;
    case StatusCode::kInvalidArgument:
    case StatusCode::kDataLoss: return 400;
    case StatusCode::kPermissionDenied: return 403;
    case StatusCode::kNotFound: return 404;
    case StatusCode::kFailedPrecondition: return 409;
    case StatusCode::kUnavailable:
    case StatusCode::kDeadlineExceeded: return 503;
    default: return 500;
  }
}

std::string ErrorJson(const Status& s) {
  return "{\"ok\":false,\"status_code\":" + std::to_string(static_cast<int>(s.code())) + ",\"error\":\"" +
         JsonEscape(s.message().empty() ? StatusCodeName(s.code()) : s.message()) + "\"}";
}

}  // namespace

Result<v1::ControlRequest> RecordRequestFromJson(const std::string& body, const std::string& default_dir) {
  auto action_field = JsonStringField(body, "action", true);
  if (!action_field.ok()) return action_field.status().WithContext("/api/record");
  const std::string action = action_field.value();
  v1::ControlRequest r;
  if (action == "start") {
    auto path = JsonStringField(body, "path", false);
    if (!path.ok()) return path.status().WithContext("/api/record");
    if (path.value().empty() && default_dir.empty())
      return InvalidArgumentError("/api/record: no \"path\" and no default recording directory");
    r.mutable_start_recording()->set_path(path.value().empty() ? default_dir : path.value());
  } else if (action == "stop") {
    r.mutable_stop_recording();
  } else {
    return InvalidArgumentError("/api/record: action must be \"start\" or \"stop\", got \"" + action + "\"");
  }
  return r;
}

Result<v1::ControlRequest> ControlRequestFromJson(const std::string& body) {
  v1::ControlRequest r;
  google::protobuf::util::JsonParseOptions options;
  options.ignore_unknown_fields = false;
  const auto st = google::protobuf::util::JsonStringToMessage(body, &r, options);
  if (!st.ok()) return InvalidArgumentError("/api/control: " + std::string(st.message()));
  r.clear_token();
  return r;
}

std::pair<unsigned, std::string> ControlReplyToHttp(const Result<v1::ControlReply>& reply) {
  if (!reply.ok()) return {HttpStatusFor(reply.status().code()), ErrorJson(reply.status())};
  const v1::ControlReply& r = reply.value();
  if (!r.ok()) {
    const auto code = static_cast<StatusCode>(r.status_code());
    return {HttpStatusFor(code == StatusCode::kOk ? StatusCode::kInternal : code),
            ErrorJson(Status(code == StatusCode::kOk ? StatusCode::kInternal : code, r.error()))};
  }
  std::string json;
  google::protobuf::util::JsonPrintOptions o;
  o.preserve_proto_field_names = true;
  (void)google::protobuf::util::MessageToJsonString(r, &json, o);
  std::string out = "{\"ok\":true";
  if (r.has_recording()) {
    out += ",\"path\":\"" + JsonEscape(r.recording().path()) + "\",\"active\":" +
           (r.recording().active() ? "true" : "false") + ",\"messages\":" + std::to_string(r.recording().messages());
  }
  out += ",\"reply\":" + (json.empty() ? std::string("{}") : json) + "}";
  return {200, out};
}

void AttachControl(Gateway& gateway, std::shared_ptr<ControlClient> client,
                   std::function<std::string()> recording_dir_for_start) {
  auto forward = [client](Result<v1::ControlRequest> request, HttpRespond respond) {
    if (!request.ok()) {
      Log("server")->warn("control over HTTP: {}", request.status().ToString());
      auto [status, body] = ControlReplyToHttp(request.status());
      return respond(status, std::move(body));
    }
    client->CallAsync(std::move(request).value(), [respond](Result<v1::ControlReply> reply) {
      auto [status, body] = ControlReplyToHttp(reply);
      respond(status, std::move(body));
    });
  };
  gateway.SetRecordHandler([forward, dir = std::move(recording_dir_for_start)](const HttpRequestInfo& info,
                                                                                HttpRespond respond) {
    forward(RecordRequestFromJson(info.body, dir ? dir() : std::string()), std::move(respond));
  });
  gateway.SetControlHandler([forward](const HttpRequestInfo& info, HttpRespond respond) {
    forward(ControlRequestFromJson(info.body), std::move(respond));
  });
}

}  // namespace hullcast::server
