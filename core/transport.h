// ZeroMQ transport helpers (DESIGN.md §2): every arrow between processes is a
// ZeroMQ socket carrying Protobuf messages as two frames, [topic, payload].
// Works on google::protobuf::MessageLite so core does not depend on proto/.
//
// Live streams and drop-oldest. ZeroMQ bounds every pipe by its high-water
// mark (HWM) but, at the mark, a PUB socket drops the NEWEST message for that
// subscriber and a PUSH/DEALER send blocks (or fails with EAGAIN). A live
// stream wants the opposite: the consumer should see the latest frame and lose
// the old ones. ZMQ_CONFLATE gives latest-only but does not support multipart
// messages, and ours are two frames, so it is not used. Instead:
//  - LiveReceiver (consumer side, any SUB/PULL): each Receive first drains
//    everything already queued in ZeroMQ into a small per-topic queue that
//    discards its oldest entry when full (counted), then hands out the oldest
//    retained message. A slow consumer therefore processes the newest
//    `keep_per_topic` messages of each topic, and ZeroMQ's own pipe is emptied
//    on every call, so its drop-newest rarely triggers (only if more than HWM
//    messages arrive during one processing step).
//  - LiveSender (producer side, PUSH/DEALER, or PUB with pub_nodrop): sends
//    never block; when ZeroMQ refuses a message (HWM reached, no peer), it
//    waits in a bounded queue that discards its oldest entry when full
//    (counted), and Flush() retries. Plain PUB fan-out to many clients keeps
//    ZeroMQ's per-subscriber drop so one slow client cannot throttle the
//    others; its subscribers use LiveReceiver.
//
// None of these objects is thread-safe (ZeroMQ sockets are not): one thread
// per socket.
#pragma once

#include <chrono>
#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include <google/protobuf/message_lite.h>
#include <zmq.hpp>

#include "core/clock.h"
#include "core/config.h"
#include "core/status.h"

namespace hullcast::transport {

// The process-wide ZeroMQ context (one I/O thread). inproc:// endpoints only
// connect sockets of the same context, so every socket of the process is made
// from this one. It is never destroyed: zmq_ctx_term at static destruction
// would block on sockets still open in other static objects.
zmq::context_t& Context();

// --- CURVE (RFC 26, CurveZMQ) ------------------------------------------------

// Z85-encoded Curve25519 keys, 40 characters each.
struct CurveKeyPair {
  std::string public_key;
  std::string secret_key;
};
// zmq_curve_keypair; Unavailable when libzmq was built without CURVE.
Result<CurveKeyPair> GenerateCurveKeyPair();
// zmq_curve_public: the public key of a Z85 secret key.
Result<std::string> CurvePublicKey(std::string_view secret_key);
// 40 characters that decode as Z85.
bool IsZ85Key(std::string_view key);

// The side that binds is usually the server. A server accepts any client that
// knows its public key (no ZAP client allow-list here); the server key is the
// secret shared through the studio config.
struct CurveOptions {
  bool server = false;
  std::string public_key;         // own key pair (a server may leave public_key empty)
  std::string secret_key;
  std::string server_public_key;  // client only: the server's public key

  static CurveOptions Server(const CurveKeyPair& own) { return {true, own.public_key, own.secret_key, {}}; }
  static CurveOptions Client(const CurveKeyPair& own, std::string server_public_key) {
    return {false, own.public_key, own.secret_key, std::move(server_public_key)};
  }
  Status Validate() const;
};

// --- Sockets -----------------------------------------------------------------

struct SocketOptions {
  // Messages queued per peer before ZeroMQ drops (PUB) or refuses (PUSH);
  // must be > 0: queues are bounded everywhere (DESIGN.md §2).
  int send_hwm = 1000;
  int recv_hwm = 1000;
  // How long close() keeps trying to deliver queued messages. 0: live data
  // is worthless later and a daemon must exit promptly.
  std::chrono::milliseconds linger{0};
  // Blocking time of Send when ZeroMQ cannot queue the message: -1 blocks,
  // 0 fails at once (Unavailable). PUB sockets never block (they drop).
  std::chrono::milliseconds send_timeout{-1};
  // ZMQ_MAXMSGSIZE: a peer sending a larger frame is disconnected, so a
  // garbage length prefix cannot make us allocate gigabytes. -1 = no limit.
  int64_t max_message_bytes = int64_t{512} << 20;
  // ZMQ_IMMEDIATE: queue only on completed connections, so PUSH does not park
  // messages on a worker that is not there.
  bool immediate = false;
  // ZMQ_XPUB_NODROP (PUB only): refuse instead of dropping at HWM, for use
  // with LiveSender on a single-subscriber link. Do not use for fan-out: one
  // slow subscriber would then hold back all of them.
  bool pub_nodrop = false;
  // SUB only: topic prefixes (ZeroMQ matches prefixes of the topic frame:
  // "cam1" also matches "cam10"). Default: everything.
  std::vector<std::string> subscriptions = {""};
  std::optional<CurveOptions> curve;

  Status Validate() const;
};

enum class Attach { kBind, kConnect };

// "@tcp://127.0.0.1:7100" binds, ">tcp://host:7100" connects (the CZMQ
// convention, handy in configs); without a prefix, `default_attach` applies.
// A connecting endpoint may list several peers, comma-separated
// ("tcp://10.0.0.11:7100,tcp://10.0.0.12:7100"): the socket connects to each.
struct Endpoint {
  Attach attach = Attach::kConnect;
  std::string address;  // tcp://, ipc:// or inproc://

  static Result<Endpoint> Parse(std::string_view spec, Attach default_attach);
  std::string ToString() const;  // with its prefix
};

// --- CURVE from the studio config ----------------------------------------------

// DESIGN.md §2: with keys in the config's security section, binding sockets
// are CURVE servers and connecting sockets clients. nullopt without keys. A
// client without configured keys uses a fresh pair (the server accepts any
// client that knows its public key).
Result<std::optional<CurveOptions>> CurveFor(const SecurityConfig& security, Attach attach);
// Process-wide CURVE: afterwards every tcp:// or ipc:// socket that
// MakeSocket creates without an explicit `options.curve` gets CurveFor(security,
// its attach), so one call at a daemon's start-up covers all of its links to
// other hosts and none is forgotten. inproc:// stays plain. Keys are checked
// here; without keys it does nothing.
Status InstallProcessCurve(const SecurityConfig& security);

// Creates a socket in Context(), applies options, then binds or connects.
// Errors (bad endpoint, address in use, invalid options) are returned.
Result<zmq::socket_t> MakeSocket(zmq::socket_type type, const Endpoint& endpoint,
                                 const SocketOptions& options = {});
inline Result<zmq::socket_t> Bind(zmq::socket_type type, std::string address, const SocketOptions& options = {}) {
  return MakeSocket(type, {Attach::kBind, std::move(address)}, options);
}
inline Result<zmq::socket_t> Connect(zmq::socket_type type, std::string address, const SocketOptions& options = {}) {
  return MakeSocket(type, {Attach::kConnect, std::move(address)}, options);
}
// ZMQ_LAST_ENDPOINT: the address actually bound, e.g. "tcp://127.0.0.1:41234"
// after binding "tcp://127.0.0.1:*".
std::string LastEndpoint(const zmq::socket_t& socket);

// --- Messages ------------------------------------------------------------------

// Serializes into a ZeroMQ frame (no intermediate copy). InvalidArgument when
// the message exceeds protobuf's 2 GiB limit or is missing required fields.
Result<zmq::message_t> SerializeToFrame(const google::protobuf::MessageLite& message);
// Parses `bytes` into `message` (cleared first); DataLoss on truncated or
// garbage input, never aborts. Protobuf's own log lines about bad input go to
// the "core" log at debug level (RouteProtobufLogs), not to stderr.
Status ParseProto(std::string_view bytes, google::protobuf::MessageLite* message);
// Installs the protobuf log handler above once per process (idempotent).
void RouteProtobufLogs();

// Two frames: [topic, serialized message]. Unavailable when ZeroMQ refuses
// (HWM reached or no peer, after send_timeout), or the socket is closed.
Status Send(zmq::socket_t& socket, std::string_view topic, const google::protobuf::MessageLite& message);
Status SendBytes(zmq::socket_t& socket, std::string_view topic, std::string_view payload);
// Any number of frames as one atomic multipart message (ROUTER envelopes).
// The frames are consumed (ZeroMQ takes their content; they are left empty).
Status SendFrames(zmq::socket_t& socket, std::vector<zmq::message_t>& frames);

struct Received {
  std::string topic;
  zmq::message_t payload;
  std::string_view bytes() const { return {static_cast<const char*>(payload.data()), payload.size()}; }
};

// Waits until the socket is readable or the deadline passes. Returns true
// when readable, false on timeout; Unavailable when the context is closing.
Result<bool> WaitReadable(zmq::socket_t& socket, const Deadline& deadline);
// One multipart message, whatever its frame count.
Result<std::vector<zmq::message_t>> ReceiveFrames(zmq::socket_t& socket, const Deadline& deadline);
// One [topic, payload] message. DeadlineExceeded when none arrives in time;
// DataLoss (message consumed) when it does not have exactly two frames.
Result<Received> Receive(zmq::socket_t& socket, const Deadline& deadline);
inline Result<Received> Receive(zmq::socket_t& socket, std::chrono::milliseconds timeout) {
  return Receive(socket, Deadline(timeout));
}
// Non-blocking: nullopt when nothing is queued.
Result<std::optional<Received>> TryReceive(zmq::socket_t& socket);

template <typename T>
struct ReceivedMessage {
  std::string topic;
  T message;
};

// Receive + ParseProto. A payload that does not parse is DataLoss (consumed).
template <typename T>
Result<ReceivedMessage<T>> ReceiveMessage(zmq::socket_t& socket, const Deadline& deadline) {
  HC_ASSIGN_OR_RETURN(Received r, Receive(socket, deadline));
  ReceivedMessage<T> out{std::move(r.topic), T()};
  Status s = ParseProto(r.bytes(), &out.message);
  if (!s.ok()) return s.WithContext("topic '" + out.topic + "'");
  return out;
}
template <typename T>
Result<ReceivedMessage<T>> ReceiveMessage(zmq::socket_t& socket, std::chrono::milliseconds timeout) {
  return ReceiveMessage<T>(socket, Deadline(timeout));
}

// --- Live streams: drop-oldest on both ends (see the top of this file) -------

struct LiveReceiverOptions {
  // Newest messages kept per topic while the consumer is busy; older ones
  // are dropped. 1 = latest only.
  size_t keep_per_topic = 1;
  // Upper bound of messages drained per Receive call, so a producer faster
  // than the drain cannot keep Receive from returning.
  size_t max_drain = 100000;
  Status Validate() const;
};

class LiveReceiver {
 public:
  // `socket` is a SUB or PULL socket; options must be valid (checked: a
  // programming error throws std::invalid_argument).
  explicit LiveReceiver(zmq::socket_t socket, LiveReceiverOptions options = {});

  // The oldest retained message after draining what ZeroMQ has queued;
  // waits until the deadline when nothing is there (DeadlineExceeded).
  Result<Received> Receive(const Deadline& deadline);
  Result<Received> Receive(std::chrono::milliseconds timeout) { return Receive(Deadline(timeout)); }

  uint64_t received() const { return received_; }   // taken from ZeroMQ
  uint64_t dropped() const { return dropped_; }     // discarded as superseded
  uint64_t dropped(const std::string& topic) const;
  uint64_t malformed() const { return malformed_; } // wrong frame count, discarded
  size_t queued() const { return queue_.size(); }
  zmq::socket_t& socket() { return socket_; }

 private:
  Status Drain();
  void Push(Received message);

  zmq::socket_t socket_;
  LiveReceiverOptions options_;
  std::deque<Received> queue_;  // arrival order
  std::unordered_map<std::string, size_t> queued_per_topic_;
  std::unordered_map<std::string, uint64_t> dropped_per_topic_;
  uint64_t received_ = 0;
  uint64_t dropped_ = 0;
  uint64_t malformed_ = 0;
};

struct LiveSenderOptions {
  // Messages waiting while ZeroMQ refuses more; the oldest is dropped when a
  // new one arrives at capacity.
  size_t queue_capacity = 4;
  Status Validate() const;
};

class LiveSender {
 public:
  // `socket`: PUSH, DEALER, or PUB with SocketOptions::pub_nodrop. With a
  // plain PUB it still works but ZeroMQ drops (newest) before this queue
  // sees anything.
  explicit LiveSender(zmq::socket_t socket, LiveSenderOptions options = {});

  // Queues the message (dropping the oldest queued one at capacity) and
  // flushes what ZeroMQ accepts; never blocks. Errors only for messages that
  // cannot be serialized or a closed socket.
  Status Send(std::string_view topic, const google::protobuf::MessageLite& message);
  Status SendBytes(std::string_view topic, std::string_view payload);
  // Hands queued messages to ZeroMQ while it accepts them; returns how many.
  Result<size_t> Flush();
  // Flushes, waiting for the socket to become writable, until the queue is
  // empty (OK) or the deadline passes (DeadlineExceeded).
  Status FlushUntil(const Deadline& deadline);

  size_t pending() const { return queue_.size(); }
  uint64_t sent() const { return sent_; }
  uint64_t dropped() const { return dropped_; }
  zmq::socket_t& socket() { return socket_; }

 private:
  struct Pending {
    std::string topic;
    zmq::message_t payload;
  };
  Status Enqueue(std::string topic, zmq::message_t payload);

  zmq::socket_t socket_;
  LiveSenderOptions options_;
  std::deque<Pending> queue_;
  uint64_t sent_ = 0;
  uint64_t dropped_ = 0;
};

}  // namespace hullcast::transport
