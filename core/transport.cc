#include "core/transport.h"

#include <algorithm>
#include <climits>
#include <mutex>
#include <stdexcept>
#include <vector>

#include <google/protobuf/stubs/logging.h>

#include "core/log.h"

namespace hullcast::transport {
namespace {

Status ZmqError(const std::string& what, int err) {
  const std::string text = what + ": " + zmq_strerror(err);
  switch (err) {
    case EAGAIN:
      return UnavailableError(text + " (high-water mark reached or no peer)");
    case ETERM:
    case ENOTSOCK:
    case EHOSTUNREACH:
      return UnavailableError(text);
    case EADDRINUSE:
    case EADDRNOTAVAIL:
    case ENODEV:
      return UnavailableError(text);
    case EINVAL:
    case EPROTONOSUPPORT:
    case ENOCOMPATPROTO:
      return InvalidArgumentError(text);
    default:
      return InternalError(text);
  }
}

// Milliseconds to pass to zmq_poll: rounded up so a 0.4 ms remainder still
// polls instead of spinning, -1 never (deadlines are finite).
long PollTimeoutMs(const Deadline& deadline) {
  const auto ns = deadline.Remaining().count();
  return static_cast<long>((ns + 999'999) / 1'000'000);
}

// Polls one socket for `events` until the deadline; true when ready.
Result<bool> WaitFor(zmq::socket_t& socket, short events, const Deadline& deadline) {
  while (true) {
    zmq_pollitem_t item{socket.handle(), 0, events, 0};
    const int rc = zmq_poll(&item, 1, PollTimeoutMs(deadline));
    if (rc < 0) {
      if (zmq_errno() == EINTR) {
        if (deadline.Expired()) return false;
        continue;
      }
      return ZmqError("zmq_poll", zmq_errno());
    }
    if (rc > 0 && (item.revents & events)) return true;
    if (deadline.Expired()) return false;
  }
}

void ProtobufLogToSpdlog(google::protobuf::LogLevel level, const char* filename, int line,
                         const std::string& message) {
  auto logger = Log("core");
  if (level >= google::protobuf::LOGLEVEL_FATAL) {
    logger->critical("protobuf {}:{}: {}", filename, line, message);
  } else {
    logger->debug("protobuf {}:{}: {}", filename, line, message);
  }
}

// Receives the remaining frames of a multipart message that we do not want.
void DiscardRest(zmq::socket_t& socket) {
  while (socket.get(zmq::sockopt::rcvmore)) {
    zmq::message_t frame;
    if (!socket.recv(frame, zmq::recv_flags::dontwait)) break;
  }
}

// Non-blocking receive of one message that must be [topic, payload].
// nullopt: nothing queued. DataLoss: a message with another frame count (consumed).
Result<std::optional<Received>> TryReceiveTwoFrames(zmq::socket_t& socket) {
  try {
    Received r;
    zmq::message_t topic;
    if (!socket.recv(topic, zmq::recv_flags::dontwait)) return std::optional<Received>();
    if (!topic.more()) {
      return DataLossError("expected 2 frames (topic, payload), got 1 (" + std::to_string(topic.size()) + " bytes)");
    }
    // Parts of a multipart message arrive atomically: the rest is there.
    if (!socket.recv(r.payload, zmq::recv_flags::dontwait)) {
      return DataLossError("multipart message ended early");
    }
    if (r.payload.more()) {
      DiscardRest(socket);
      return DataLossError("expected 2 frames (topic, payload), got more");
    }
    r.topic.assign(static_cast<const char*>(topic.data()), topic.size());
    return std::optional<Received>(std::move(r));
  } catch (const zmq::error_t& e) {
    return ZmqError("recv", e.num());
  }
}

// true: queued; false: ZeroMQ refused it (HWM reached, no peer, send
// timeout), nothing was queued.
Result<bool> SendTwoFrames(zmq::socket_t& socket, std::string_view topic, zmq::message_t& payload,
                           zmq::send_flags extra) {
  try {
    zmq::message_t topic_frame(topic.data(), topic.size());
    if (!socket.send(topic_frame, zmq::send_flags::sndmore | extra)) return false;
    // Once the first part is queued, ZeroMQ accepts the rest of the message
    // (multipart delivery is atomic), so this does not fail with EAGAIN.
    if (!socket.send(payload, extra)) return InternalError("send: payload refused after its topic frame");
    return true;
  } catch (const zmq::error_t& e) {
    return ZmqError("send", e.num());
  }
}

Status SendOrUnavailable(zmq::socket_t& socket, std::string_view topic, zmq::message_t& payload) {
  HC_ASSIGN_OR_RETURN(bool sent, SendTwoFrames(socket, topic, payload, zmq::send_flags::none));
  if (!sent) return ZmqError("send topic '" + std::string(topic) + "'", EAGAIN);
  return Status::Ok();
}

}  // namespace

zmq::context_t& Context() {
  static zmq::context_t* context = new zmq::context_t(1);
  return *context;
}

// --- CURVE ---------------------------------------------------------------------

bool IsZ85Key(std::string_view key) {
  if (key.size() != 40) return false;
  const std::string copy(key);
  uint8_t decoded[32];
  return zmq_z85_decode(decoded, copy.c_str()) != nullptr;
}

Result<CurveKeyPair> GenerateCurveKeyPair() {
  if (!zmq_has("curve")) return UnavailableError("libzmq was built without CURVE support");
  char pub[41] = {}, sec[41] = {};
  if (zmq_curve_keypair(pub, sec) != 0) return ZmqError("zmq_curve_keypair", zmq_errno());
  return CurveKeyPair{pub, sec};
}

Result<std::string> CurvePublicKey(std::string_view secret_key) {
  if (!IsZ85Key(secret_key)) return InvalidArgumentError("CURVE secret key must be 40 Z85 characters");
  const std::string secret(secret_key);
  char pub[41] = {};
  if (zmq_curve_public(pub, secret.c_str()) != 0) return ZmqError("zmq_curve_public", zmq_errno());
  return std::string(pub);
}

Status CurveOptions::Validate() const {
  if (!IsZ85Key(secret_key)) return InvalidArgumentError("curve.secret_key must be 40 Z85 characters");
  if (!public_key.empty() && !IsZ85Key(public_key)) {
    return InvalidArgumentError("curve.public_key must be 40 Z85 characters");
  }
  if (server) {
    if (!server_public_key.empty()) return InvalidArgumentError("curve.server_public_key is for clients only");
  } else {
    if (public_key.empty()) return InvalidArgumentError("curve client needs its public_key");
    if (!IsZ85Key(server_public_key)) {
      return InvalidArgumentError("curve client needs server_public_key (40 Z85 characters)");
    }
  }
  if (!zmq_has("curve")) return UnavailableError("libzmq was built without CURVE support");
  return Status::Ok();
}

// --- Sockets ---------------------------------------------------------------------

Status SocketOptions::Validate() const {
  if (send_hwm <= 0 || recv_hwm <= 0) {
    return InvalidArgumentError("send_hwm and recv_hwm must be positive (bounded queues)");
  }
  if (linger.count() < -1) return InvalidArgumentError("linger must be >= -1 ms");
  if (send_timeout.count() < -1) return InvalidArgumentError("send_timeout must be >= -1 ms");
  if (linger.count() > INT_MAX || send_timeout.count() > INT_MAX) {
    return InvalidArgumentError("linger and send_timeout must fit in an int of milliseconds");
  }
  if (max_message_bytes < -1 || max_message_bytes == 0) {
    return InvalidArgumentError("max_message_bytes must be positive or -1 (no limit)");
  }
  if (curve) HC_RETURN_IF_ERROR(curve->Validate());
  return Status::Ok();
}

Result<Endpoint> Endpoint::Parse(std::string_view spec, Attach default_attach) {
  Endpoint e{default_attach, {}};
  if (!spec.empty() && (spec.front() == '@' || spec.front() == '>')) {
    e.attach = spec.front() == '@' ? Attach::kBind : Attach::kConnect;
    spec.remove_prefix(1);
  }
  e.address = std::string(spec);
  for (std::string_view scheme : {"tcp://", "ipc://", "inproc://"}) {
    if (spec.substr(0, scheme.size()) == scheme && spec.size() > scheme.size()) return e;
  }
  return InvalidArgumentError("endpoint '" + std::string(spec) + "' is not tcp://, ipc:// or inproc://");
}

std::string Endpoint::ToString() const { return (attach == Attach::kBind ? "@" : ">") + address; }

namespace {

struct ProcessCurve {
  std::mutex mu;
  std::optional<CurveOptions> server, client;
};
ProcessCurve& TheProcessCurve() {
  static ProcessCurve* curve = new ProcessCurve;  // never destroyed: sockets may close at exit
  return *curve;
}

}  // namespace

Result<std::optional<CurveOptions>> CurveFor(const SecurityConfig& security, Attach attach) {
  if (!security.curve_enabled()) return std::optional<CurveOptions>();
  if (attach == Attach::kBind) {
    if (security.server_secret_key.empty()) {
      return InvalidArgumentError("security: server_secret_key is needed to bind with CURVE");
    }
    CurveOptions server = CurveOptions::Server({security.server_public_key, security.server_secret_key});
    HC_RETURN_IF_ERROR(server.Validate().WithContext("security"));
    return std::optional(server);
  }
  CurveKeyPair own{security.client_public_key, security.client_secret_key};
  if (own.secret_key.empty()) {
    HC_ASSIGN_OR_RETURN(own, GenerateCurveKeyPair());
  } else if (own.public_key.empty()) {
    HC_ASSIGN_OR_RETURN(own.public_key, CurvePublicKey(own.secret_key));
  }
  CurveOptions client = CurveOptions::Client(own, security.server_public_key);
  HC_RETURN_IF_ERROR(client.Validate().WithContext("security"));
  return std::optional(client);
}

Status InstallProcessCurve(const SecurityConfig& security) {
  HC_ASSIGN_OR_RETURN(auto server, CurveFor(security, Attach::kBind));
  HC_ASSIGN_OR_RETURN(auto client, CurveFor(security, Attach::kConnect));
  ProcessCurve& pc = TheProcessCurve();
  std::lock_guard lock(pc.mu);
  pc.server = std::move(server);
  pc.client = std::move(client);
  return Status::Ok();
}

Result<zmq::socket_t> MakeSocket(zmq::socket_type type, const Endpoint& endpoint, const SocketOptions& given) {
  HC_RETURN_IF_ERROR(given.Validate());
  SocketOptions options = given;
  if (!options.curve && endpoint.address.rfind("inproc://", 0) != 0) {
    ProcessCurve& pc = TheProcessCurve();
    std::lock_guard lock(pc.mu);
    options.curve = endpoint.attach == Attach::kBind ? pc.server : pc.client;
  }
  HC_ASSIGN_OR_RETURN(Endpoint checked, Endpoint::Parse(endpoint.address, endpoint.attach));
  if (checked.attach != endpoint.attach) return InvalidArgumentError("endpoint prefix conflicts with attach");
  // A connecting socket may name several peers, comma-separated: an assembler's
  // SUB connects to the PUB of every capture host, a gateway's to every host's
  // health stream (ZeroMQ fair-queues them). A socket binds one address only.
  std::vector<std::string> addresses;
  for (size_t begin = 0; begin <= checked.address.size();) {
    const size_t comma = std::min(checked.address.find(',', begin), checked.address.size());
    addresses.push_back(checked.address.substr(begin, comma - begin));
    begin = comma + 1;
  }
  for (const std::string& address : addresses) {
    HC_RETURN_IF_ERROR(Endpoint::Parse(address, checked.attach).status());
  }
  if (checked.attach == Attach::kBind && addresses.size() > 1) {
    return InvalidArgumentError("bind " + checked.address + ": a socket binds one address, not a list");
  }
  try {
    zmq::socket_t socket(Context(), type);
    socket.set(zmq::sockopt::sndhwm, options.send_hwm);
    socket.set(zmq::sockopt::rcvhwm, options.recv_hwm);
    socket.set(zmq::sockopt::linger, static_cast<int>(options.linger.count()));
    socket.set(zmq::sockopt::sndtimeo, static_cast<int>(options.send_timeout.count()));
    socket.set(zmq::sockopt::maxmsgsize, options.max_message_bytes);
    if (options.immediate) socket.set(zmq::sockopt::immediate, 1);
    if (options.pub_nodrop) {
      if (type != zmq::socket_type::pub && type != zmq::socket_type::xpub) {
        return InvalidArgumentError("pub_nodrop applies to PUB/XPUB sockets only");
      }
      socket.set(zmq::sockopt::xpub_nodrop, 1);
    }
    if (options.curve) {
      const CurveOptions& c = *options.curve;
      if (c.server) {
        socket.set(zmq::sockopt::curve_server, 1);
        socket.set(zmq::sockopt::curve_secretkey, c.secret_key);
      } else {
        socket.set(zmq::sockopt::curve_serverkey, c.server_public_key);
        socket.set(zmq::sockopt::curve_publickey, c.public_key);
        socket.set(zmq::sockopt::curve_secretkey, c.secret_key);
      }
    }
    if (type == zmq::socket_type::sub) {
      for (const std::string& topic : options.subscriptions) socket.set(zmq::sockopt::subscribe, topic);
    }
    if (checked.attach == Attach::kBind) {
      socket.bind(checked.address);
    } else {
      for (const std::string& address : addresses) socket.connect(address);
    }
    return socket;
  } catch (const zmq::error_t& e) {
    return ZmqError((endpoint.attach == Attach::kBind ? "bind " : "connect ") + endpoint.address, e.num());
  }
}

std::string LastEndpoint(const zmq::socket_t& socket) {
  try {
    return socket.get(zmq::sockopt::last_endpoint);
  } catch (const zmq::error_t&) {
    return {};
  }
}

// --- Messages ------------------------------------------------------------------

void RouteProtobufLogs() {
  static std::once_flag once;
  std::call_once(once, [] { google::protobuf::SetLogHandler(&ProtobufLogToSpdlog); });
}

Result<zmq::message_t> SerializeToFrame(const google::protobuf::MessageLite& message) {
  const size_t size = message.ByteSizeLong();
  if (size > static_cast<size_t>(INT_MAX)) {
    return InvalidArgumentError(message.GetTypeName() + ": " + std::to_string(size) +
                                " bytes exceed protobuf's 2 GiB limit");
  }
  zmq::message_t frame(size);
  if (!message.SerializeToArray(frame.data(), static_cast<int>(size))) {
    return InvalidArgumentError(message.GetTypeName() + ": serialization failed");
  }
  return frame;
}

Status ParseProto(std::string_view bytes, google::protobuf::MessageLite* message) {
  RouteProtobufLogs();
  message->Clear();
  if (bytes.size() > static_cast<size_t>(INT_MAX)) {
    return InvalidArgumentError(message->GetTypeName() + ": " + std::to_string(bytes.size()) +
                                " bytes exceed protobuf's 2 GiB limit");
  }
  if (!message->ParseFromArray(bytes.data(), static_cast<int>(bytes.size()))) {
    message->Clear();
    return DataLossError(message->GetTypeName() + ": malformed or truncated protobuf (" +
                         std::to_string(bytes.size()) + " bytes)");
  }
  return Status::Ok();
}

Status Send(zmq::socket_t& socket, std::string_view topic, const google::protobuf::MessageLite& message) {
  HC_ASSIGN_OR_RETURN(zmq::message_t payload, SerializeToFrame(message));
  return SendOrUnavailable(socket, topic, payload);
}

Status SendBytes(zmq::socket_t& socket, std::string_view topic, std::string_view payload) {
  zmq::message_t frame(payload.data(), payload.size());
  return SendOrUnavailable(socket, topic, frame);
}

Status SendFrames(zmq::socket_t& socket, std::vector<zmq::message_t>& frames) {
  if (frames.empty()) return InvalidArgumentError("SendFrames: no frames");
  try {
    for (size_t i = 0; i < frames.size(); ++i) {
      const auto flags = i + 1 < frames.size() ? zmq::send_flags::sndmore : zmq::send_flags::none;
      if (!socket.send(frames[i], flags)) return ZmqError("send frame " + std::to_string(i), EAGAIN);
    }
    return Status::Ok();
  } catch (const zmq::error_t& e) {
    return ZmqError("send", e.num());
  }
}

Result<bool> WaitReadable(zmq::socket_t& socket, const Deadline& deadline) {
  return WaitFor(socket, ZMQ_POLLIN, deadline);
}

Result<std::vector<zmq::message_t>> ReceiveFrames(zmq::socket_t& socket, const Deadline& deadline) {
  while (true) {
    HC_ASSIGN_OR_RETURN(bool readable, WaitReadable(socket, deadline));
    if (!readable) return DeadlineExceededError("no message within the deadline");
    try {
      std::vector<zmq::message_t> frames;
      zmq::message_t frame;
      if (!socket.recv(frame, zmq::recv_flags::dontwait)) continue;  // raced away; poll again
      bool more = frame.more();
      frames.push_back(std::move(frame));
      while (more) {
        zmq::message_t next;
        if (!socket.recv(next, zmq::recv_flags::dontwait)) return DataLossError("multipart message ended early");
        more = next.more();
        frames.push_back(std::move(next));
      }
      return frames;
    } catch (const zmq::error_t& e) {
      return ZmqError("recv", e.num());
    }
  }
}

Result<std::optional<Received>> TryReceive(zmq::socket_t& socket) { return TryReceiveTwoFrames(socket); }

Result<Received> Receive(zmq::socket_t& socket, const Deadline& deadline) {
  while (true) {
    HC_ASSIGN_OR_RETURN(std::optional<Received> r, TryReceiveTwoFrames(socket));
    if (r) return std::move(*r);
    HC_ASSIGN_OR_RETURN(bool readable, WaitReadable(socket, deadline));
    if (!readable) return DeadlineExceededError("no message within the deadline");
  }
}

// --- LiveReceiver ------------------------------------------------------------

Status LiveReceiverOptions::Validate() const {
  if (keep_per_topic == 0) return InvalidArgumentError("keep_per_topic must be at least 1");
  if (max_drain == 0) return InvalidArgumentError("max_drain must be at least 1");
  return Status::Ok();
}

LiveReceiver::LiveReceiver(zmq::socket_t socket, LiveReceiverOptions options)
    : socket_(std::move(socket)), options_(options) {
  Status s = options_.Validate();
  if (!s.ok()) throw std::invalid_argument("LiveReceiver: " + s.ToString());
}

uint64_t LiveReceiver::dropped(const std::string& topic) const {
  auto it = dropped_per_topic_.find(topic);
  return it == dropped_per_topic_.end() ? 0 : it->second;
}

void LiveReceiver::Push(Received message) {
  size_t& count = queued_per_topic_[message.topic];
  if (count >= options_.keep_per_topic) {
    // Evict this topic's oldest retained message: the queue is short
    // (keep_per_topic × topics), so a scan is cheaper than an index.
    for (auto it = queue_.begin(); it != queue_.end(); ++it) {
      if (it->topic == message.topic) {
        queue_.erase(it);
        break;
      }
    }
    --count;
    ++dropped_;
    ++dropped_per_topic_[message.topic];
  }
  ++count;
  queue_.push_back(std::move(message));
}

Status LiveReceiver::Drain() {
  for (size_t i = 0; i < options_.max_drain; ++i) {
    auto r = TryReceiveTwoFrames(socket_);
    if (!r.ok()) {
      if (r.status().code() != StatusCode::kDataLoss) return r.status();
      ++malformed_;
      Log("core")->debug("live receiver: dropped malformed message: {}", r.status().ToString());
      continue;
    }
    if (!r->has_value()) return Status::Ok();
    ++received_;
    Push(std::move(**r));
  }
  return Status::Ok();
}

Result<Received> LiveReceiver::Receive(const Deadline& deadline) {
  while (true) {
    HC_RETURN_IF_ERROR(Drain());
    if (!queue_.empty()) {
      Received out = std::move(queue_.front());
      queue_.pop_front();
      auto it = queued_per_topic_.find(out.topic);
      if (--it->second == 0) queued_per_topic_.erase(it);
      return out;
    }
    HC_ASSIGN_OR_RETURN(bool readable, WaitReadable(socket_, deadline));
    if (!readable) return DeadlineExceededError("no message within the deadline");
  }
}

// --- LiveSender ----------------------------------------------------------------

Status LiveSenderOptions::Validate() const {
  if (queue_capacity == 0) return InvalidArgumentError("queue_capacity must be at least 1");
  return Status::Ok();
}

LiveSender::LiveSender(zmq::socket_t socket, LiveSenderOptions options)
    : socket_(std::move(socket)), options_(options) {
  Status s = options_.Validate();
  if (!s.ok()) throw std::invalid_argument("LiveSender: " + s.ToString());
}

Status LiveSender::Enqueue(std::string topic, zmq::message_t payload) {
  if (queue_.size() >= options_.queue_capacity) {
    queue_.pop_front();
    ++dropped_;
  }
  queue_.push_back({std::move(topic), std::move(payload)});
  auto flushed = Flush();
  return flushed.ok() ? Status::Ok() : flushed.status();
}

Status LiveSender::Send(std::string_view topic, const google::protobuf::MessageLite& message) {
  HC_ASSIGN_OR_RETURN(zmq::message_t payload, SerializeToFrame(message));
  return Enqueue(std::string(topic), std::move(payload));
}

Status LiveSender::SendBytes(std::string_view topic, std::string_view payload) {
  return Enqueue(std::string(topic), zmq::message_t(payload.data(), payload.size()));
}

Result<size_t> LiveSender::Flush() {
  size_t count = 0;
  while (!queue_.empty()) {
    Pending& p = queue_.front();
    HC_ASSIGN_OR_RETURN(bool sent, SendTwoFrames(socket_, p.topic, p.payload, zmq::send_flags::dontwait));
    if (!sent) break;  // refused (HWM, no peer): keep it for the next Flush
    queue_.pop_front();
    ++sent_;
    ++count;
  }
  return count;
}

Status LiveSender::FlushUntil(const Deadline& deadline) {
  while (true) {
    HC_ASSIGN_OR_RETURN(size_t n, Flush());
    (void)n;
    if (queue_.empty()) return Status::Ok();
    HC_ASSIGN_OR_RETURN(bool writable, WaitFor(socket_, ZMQ_POLLOUT, deadline));
    if (!writable) return DeadlineExceededError(std::to_string(queue_.size()) + " messages still queued");
  }
}

}  // namespace hullcast::transport
