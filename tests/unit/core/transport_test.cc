#include "core/transport.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <string>
#include <vector>

#include <google/protobuf/wrappers.pb.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace hullcast::transport {
namespace {

using namespace std::chrono_literals;
using ::testing::HasSubstr;
using ::testing::StartsWith;

enum class Kind { kInproc, kTcp };

std::string BindAddress(Kind kind) {
  static std::atomic<int> counter{0};
  return kind == Kind::kInproc ? "inproc://transport-test-" + std::to_string(counter++) : "tcp://127.0.0.1:*";
}

// A bound socket and one connected to it, over inproc or loopback TCP.
struct Pair {
  zmq::socket_t bound;
  zmq::socket_t connected;
};
Pair MakePair(Kind kind, zmq::socket_type bound_type, const SocketOptions& bound_options, zmq::socket_type connected_type,
              const SocketOptions& connected_options) {
  auto bound = Bind(bound_type, BindAddress(kind), bound_options);
  if (!bound.ok()) throw std::runtime_error(bound.status().ToString());
  auto connected = Connect(connected_type, LastEndpoint(*bound), connected_options);
  if (!connected.ok()) throw std::runtime_error(connected.status().ToString());
  return {std::move(*bound), std::move(*connected)};
}

// PUB/SUB subscriptions reach the publisher asynchronously: publish probes
// until one arrives (bounded by a deadline), then drain what is queued.
::testing::AssertionResult AwaitSubscription(zmq::socket_t& pub, zmq::socket_t& sub, const std::string& topic,
                                             std::chrono::milliseconds budget = 5000ms) {
  Deadline deadline(budget);
  while (!deadline.Expired()) {
    Status s = SendBytes(pub, topic, "probe");
    if (!s.ok()) return ::testing::AssertionFailure() << s.ToString();
    auto r = Receive(sub, 10ms);
    if (r.ok()) {
      // TCP may still carry probes sent just before: take them too.
      while (Receive(sub, 20ms).ok()) {
      }
      return ::testing::AssertionSuccess();
    }
    if (r.status().code() != StatusCode::kDeadlineExceeded) return ::testing::AssertionFailure() << r.status().ToString();
  }
  return ::testing::AssertionFailure() << "no probe on '" << topic << "' within " << budget.count() << " ms";
}

int Seq(const Received& r) { return std::stoi(std::string(r.bytes())); }

class TransportTest : public ::testing::TestWithParam<Kind> {};

INSTANTIATE_TEST_SUITE_P(Transports, TransportTest, ::testing::Values(Kind::kInproc, Kind::kTcp),
                         [](const auto& info) { return info.param == Kind::kInproc ? "inproc" : "tcp"; });

TEST(Endpoint, ParsesPrefixesAndRejectsUnknownSchemes) {
  auto bind = Endpoint::Parse("@tcp://127.0.0.1:7100", Attach::kConnect);
  ASSERT_TRUE(bind.ok());
  EXPECT_EQ(bind->attach, Attach::kBind);
  EXPECT_EQ(bind->address, "tcp://127.0.0.1:7100");
  EXPECT_EQ(bind->ToString(), "@tcp://127.0.0.1:7100");
  auto conn = Endpoint::Parse(">inproc://x", Attach::kBind);
  ASSERT_TRUE(conn.ok());
  EXPECT_EQ(conn->attach, Attach::kConnect);
  auto plain = Endpoint::Parse("ipc:///tmp/x", Attach::kBind);
  ASSERT_TRUE(plain.ok());
  EXPECT_EQ(plain->attach, Attach::kBind);
  EXPECT_EQ(Endpoint::Parse("udp://1.2.3.4:5", Attach::kBind).status().code(), StatusCode::kInvalidArgument);
  EXPECT_FALSE(Endpoint::Parse("tcp://", Attach::kBind).ok());
}

TEST(SocketOptions, Validate) {
  SocketOptions o;
  EXPECT_TRUE(o.Validate().ok());
  o.send_hwm = 0;
  EXPECT_THAT(o.Validate().message(), HasSubstr("positive"));
  o = {};
  o.linger = -2ms;
  EXPECT_FALSE(o.Validate().ok());
  o = {};
  o.max_message_bytes = 0;
  EXPECT_FALSE(o.Validate().ok());
  o = {};
  o.curve = CurveOptions{};  // no keys
  EXPECT_THAT(o.Validate().message(), HasSubstr("secret_key"));
  EXPECT_FALSE(LiveReceiverOptions{0}.Validate().ok());
  EXPECT_FALSE(LiveSenderOptions{0}.Validate().ok());
  EXPECT_THROW(LiveReceiver(zmq::socket_t(Context(), zmq::socket_type::sub), LiveReceiverOptions{0}),
               std::invalid_argument);
}

TEST(Sockets, BindLoopbackWildcardReportsActualEndpoint) {
  auto pub = Bind(zmq::socket_type::pub, "tcp://127.0.0.1:*");
  ASSERT_TRUE(pub.ok()) << pub.status().ToString();
  const std::string endpoint = LastEndpoint(*pub);
  ASSERT_THAT(endpoint, StartsWith("tcp://127.0.0.1:"));
  const int port = std::stoi(endpoint.substr(std::string("tcp://127.0.0.1:").size()));
  EXPECT_GT(port, 0);
  // The same port again is refused with a Status, not an exception.
  auto again = Bind(zmq::socket_type::pub, endpoint);
  ASSERT_FALSE(again.ok());
  EXPECT_EQ(again.status().code(), StatusCode::kUnavailable);
  EXPECT_THAT(again.status().message(), HasSubstr(endpoint));
  // A malformed address is an error too.
  EXPECT_FALSE(Bind(zmq::socket_type::pub, "tcp://127.0.0.1:notaport").ok());
  EXPECT_FALSE(Bind(zmq::socket_type::pub, "bogus").ok());
  // An option invalid for the socket type.
  SocketOptions nodrop;
  nodrop.pub_nodrop = true;
  EXPECT_EQ(Bind(zmq::socket_type::push, "inproc://nodrop-push", nodrop).status().code(), StatusCode::kInvalidArgument);
}

// Several capture hosts publish to one assembler: its SUB connects to a
// comma-separated list of PUBs and hears every one of them.
TEST(Sockets, ConnectsToEveryPeerOfAList) {
  auto pub_a = Bind(zmq::socket_type::pub, "tcp://127.0.0.1:*");
  auto pub_b = Bind(zmq::socket_type::pub, "tcp://127.0.0.1:*");
  ASSERT_TRUE(pub_a.ok() && pub_b.ok());
  const std::string list = LastEndpoint(*pub_a) + "," + LastEndpoint(*pub_b);
  auto sub = Connect(zmq::socket_type::sub, list);
  ASSERT_TRUE(sub.ok()) << sub.status().ToString();
  ASSERT_TRUE(AwaitSubscription(*pub_a, *sub, "a"));
  ASSERT_TRUE(AwaitSubscription(*pub_b, *sub, "b"));
  ASSERT_TRUE(SendBytes(*pub_a, "a", "from a").ok());
  ASSERT_TRUE(SendBytes(*pub_b, "b", "from b").ok());
  std::vector<std::string> got;
  while (got.size() < 2) {
    auto r = Receive(*sub, 5000ms);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    if (r->bytes() != "probe") got.push_back(std::string(r->bytes()));
  }
  std::sort(got.begin(), got.end());
  EXPECT_EQ(got, (std::vector<std::string>{"from a", "from b"}));
  // A list cannot be bound, and every element must be an endpoint.
  auto bind_list = Bind(zmq::socket_type::pub, "tcp://127.0.0.1:*,tcp://127.0.0.1:*");
  ASSERT_FALSE(bind_list.ok());
  EXPECT_THAT(bind_list.status().message(), HasSubstr("binds one address"));
  EXPECT_FALSE(Connect(zmq::socket_type::sub, LastEndpoint(*pub_a) + ",bogus").ok());
  EXPECT_FALSE(Connect(zmq::socket_type::sub, LastEndpoint(*pub_a) + ",").ok());
}

TEST_P(TransportTest, TopicFilteringIsByPrefix) {
  SocketOptions sub_options;
  sub_options.subscriptions = {"cam1", "mesh"};
  Pair p = MakePair(GetParam(), zmq::socket_type::pub, {}, zmq::socket_type::sub, sub_options);
  ASSERT_TRUE(AwaitSubscription(p.bound, p.connected, "mesh"));
  for (const char* topic : {"cam2", "cam1", "track", "cam10", "mesh"}) {
    ASSERT_TRUE(SendBytes(p.bound, topic, topic).ok());
  }
  std::vector<std::string> topics;
  while (topics.size() < 3) {
    auto r = Receive(p.connected, 5000ms);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    EXPECT_EQ(r->topic, std::string(r->bytes()));
    topics.push_back(r->topic);
  }
  // ZeroMQ matches prefixes: "cam1" lets "cam10" through; cam2 and track never arrive.
  EXPECT_EQ(topics, (std::vector<std::string>{"cam1", "cam10", "mesh"}));
  auto none = Receive(p.connected, 100ms);
  EXPECT_EQ(none.status().code(), StatusCode::kDeadlineExceeded);
}

TEST_P(TransportTest, ReceiveHonoursDeadline) {
  Pair p = MakePair(GetParam(), zmq::socket_type::pub, {}, zmq::socket_type::sub, {});
  Stopwatch watch;
  auto r = Receive(p.connected, 80ms);
  const double ms = watch.ElapsedMs();
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kDeadlineExceeded);
  EXPECT_GE(ms, 79.0);
  EXPECT_LT(ms, 2000.0);
  auto frames = ReceiveFrames(p.connected, Deadline(10ms));
  EXPECT_EQ(frames.status().code(), StatusCode::kDeadlineExceeded);
  auto none = TryReceive(p.connected);
  ASSERT_TRUE(none.ok());
  EXPECT_FALSE(none->has_value());
}

TEST_P(TransportTest, TypedMessagesAndMalformedInput) {
  Pair p = MakePair(GetParam(), zmq::socket_type::push, {}, zmq::socket_type::pull, {});
  google::protobuf::StringValue value;
  value.set_value("hello hull");
  ASSERT_TRUE(Send(p.bound, "greeting", value).ok());
  auto got = ReceiveMessage<google::protobuf::StringValue>(p.connected, 5000ms);
  ASSERT_TRUE(got.ok()) << got.status().ToString();
  EXPECT_EQ(got->topic, "greeting");
  EXPECT_EQ(got->message.value(), "hello hull");

  // Garbage payload: DataLoss, consumed, the socket keeps working.
  ASSERT_TRUE(SendBytes(p.bound, "junk", std::string("\x0f\xff\xff", 3)).ok());
  auto junk = ReceiveMessage<google::protobuf::StringValue>(p.connected, 5000ms);
  EXPECT_EQ(junk.status().code(), StatusCode::kDataLoss);
  EXPECT_THAT(junk.status().message(), HasSubstr("topic 'junk'"));

  // Wrong frame counts: one frame, three frames.
  std::vector<zmq::message_t> one;
  one.emplace_back(std::string_view("lonely"));
  ASSERT_TRUE(SendFrames(p.bound, one).ok());
  std::vector<zmq::message_t> three;
  for (const char* f : {"a", "b", "c"}) three.emplace_back(std::string_view(f));
  ASSERT_TRUE(SendFrames(p.bound, three).ok());
  ASSERT_TRUE(Send(p.bound, "after", value).ok());
  EXPECT_EQ(Receive(p.connected, 5000ms).status().code(), StatusCode::kDataLoss);
  EXPECT_EQ(Receive(p.connected, 5000ms).status().code(), StatusCode::kDataLoss);
  auto after = Receive(p.connected, 5000ms);
  ASSERT_TRUE(after.ok()) << after.status().ToString();
  EXPECT_EQ(after->topic, "after");

  // ReceiveFrames takes any frame count. (SendFrames consumed the frames.)
  EXPECT_EQ(three[2].size(), 0u);
  three.clear();
  for (const char* f : {"a", "b", "c"}) three.emplace_back(std::string_view(f));
  ASSERT_TRUE(SendFrames(p.bound, three).ok());
  auto frames = ReceiveFrames(p.connected, Deadline(5000ms));
  ASSERT_TRUE(frames.ok());
  ASSERT_EQ(frames->size(), 3u);
  EXPECT_EQ(frames->at(2).to_string(), "c");
}

TEST(Sockets, SendWithoutPeerFailsInsteadOfBlocking) {
  SocketOptions o;
  o.send_timeout = 0ms;
  o.immediate = true;  // no completed connection → nothing to queue on
  auto push = Connect(zmq::socket_type::push, "tcp://127.0.0.1:1", o);  // nobody listens on port 1
  ASSERT_TRUE(push.ok()) << push.status().ToString();
  Status s = SendBytes(*push, "x", "y");
  EXPECT_EQ(s.code(), StatusCode::kUnavailable);
  EXPECT_THAT(s.message(), HasSubstr("high-water mark"));
}

// ZeroMQ's own behaviour at the high-water mark, the reason for LiveReceiver:
// PUB keeps the oldest and drops the newest for a subscriber that does not read.
TEST(HighWaterMark, PlainPubDropsNewest) {
  SocketOptions small;
  small.send_hwm = 4;
  small.recv_hwm = 4;
  Pair p = MakePair(Kind::kInproc, zmq::socket_type::pub, small, zmq::socket_type::sub, small);
  ASSERT_TRUE(AwaitSubscription(p.bound, p.connected, "probe"));
  for (int i = 0; i < 100; ++i) ASSERT_TRUE(SendBytes(p.bound, "live", std::to_string(i)).ok());
  std::vector<int> got;
  while (true) {
    auto r = TryReceive(p.connected);
    ASSERT_TRUE(r.ok());
    if (!r->has_value()) break;
    got.push_back(Seq(**r));
  }
  ASSERT_FALSE(got.empty());
  EXPECT_LE(got.size(), 8u);
  EXPECT_EQ(got.front(), 0);
  EXPECT_LT(got.back(), 99);  // the newest were dropped
}

TEST_P(TransportTest, LiveReceiverKeepsNewestAndCountsDropped) {
  Pair p = MakePair(GetParam(), zmq::socket_type::pub, {}, zmq::socket_type::sub, {});
  ASSERT_TRUE(AwaitSubscription(p.bound, p.connected, "probe"));
  LiveReceiver live(std::move(p.connected), LiveReceiverOptions{2});
  constexpr int kCount = 200;
  for (int i = 0; i < kCount; ++i) ASSERT_TRUE(SendBytes(p.bound, "live", std::to_string(i)).ok());
  std::vector<int> got;
  Deadline deadline(5000ms);
  while (got.empty() || got.back() != kCount - 1) {
    auto r = live.Receive(deadline);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    got.push_back(Seq(*r));
  }
  for (size_t i = 1; i < got.size(); ++i) EXPECT_LT(got[i - 1], got[i]);
  // Nothing lost inside ZeroMQ (HWM 1000): every message was handed out or
  // dropped by the live queue, which drops the oldest.
  EXPECT_EQ(got.size() + live.dropped(), static_cast<size_t>(kCount));
  EXPECT_EQ(live.dropped("live"), live.dropped());
  if (GetParam() == Kind::kInproc) {
    // inproc delivers synchronously: all 200 were queued at the first call.
    EXPECT_EQ(got, (std::vector<int>{kCount - 2, kCount - 1}));
    EXPECT_EQ(live.dropped(), static_cast<uint64_t>(kCount - 2));
  }
  EXPECT_EQ(live.Receive(50ms).status().code(), StatusCode::kDeadlineExceeded);
}

TEST(HighWaterMark, LiveReceiverDropsPerTopic) {
  Pair p = MakePair(Kind::kInproc, zmq::socket_type::pub, {}, zmq::socket_type::sub, {});
  ASSERT_TRUE(AwaitSubscription(p.bound, p.connected, "probe"));
  LiveReceiver live(std::move(p.connected), LiveReceiverOptions{1});
  for (int i = 0; i < 50; ++i) {
    ASSERT_TRUE(SendBytes(p.bound, "cam0", std::to_string(i)).ok());
    ASSERT_TRUE(SendBytes(p.bound, "cam1", std::to_string(100 + i)).ok());
  }
  ASSERT_TRUE(SendBytes(p.bound, "health", "7").ok());
  // A burst on one camera does not push out the other cameras' latest frame.
  std::vector<std::pair<std::string, int>> got;
  for (int i = 0; i < 3; ++i) {
    auto r = live.Receive(1000ms);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    got.emplace_back(r->topic, Seq(*r));
  }
  EXPECT_EQ(got, (std::vector<std::pair<std::string, int>>{{"cam0", 49}, {"cam1", 149}, {"health", 7}}));
  EXPECT_EQ(live.dropped("cam0"), 49u);
  EXPECT_EQ(live.dropped("cam1"), 49u);
  EXPECT_EQ(live.dropped("health"), 0u);
  EXPECT_EQ(live.received(), 101u);
}

TEST(HighWaterMark, LiveReceiverSkipsMalformed) {
  Pair p = MakePair(Kind::kInproc, zmq::socket_type::push, {}, zmq::socket_type::pull, {});
  LiveReceiver live(std::move(p.connected));
  std::vector<zmq::message_t> one;
  one.emplace_back(std::string_view("lonely"));
  ASSERT_TRUE(SendFrames(p.bound, one).ok());
  ASSERT_TRUE(SendBytes(p.bound, "ok", "1").ok());
  auto r = live.Receive(1000ms);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->topic, "ok");
  EXPECT_EQ(live.malformed(), 1u);
}

TEST_P(TransportTest, LiveSenderDropsOldestWhenPeerIsSlow) {
  SocketOptions small;
  small.send_hwm = 2;
  small.recv_hwm = 2;
  // PULL binds (a worker pool endpoint), PUSH connects.
  Pair p = MakePair(GetParam(), zmq::socket_type::pull, small, zmq::socket_type::push, small);
  LiveSender sender(std::move(p.connected), LiveSenderOptions{3});
  constexpr int kCount = 100;
  // Large payloads over TCP so the kernel's socket buffers fill as well.
  const std::string pad(GetParam() == Kind::kTcp ? 256 * 1024 : 0, ' ');
  for (int i = 0; i < kCount; ++i) ASSERT_TRUE(sender.SendBytes("viewset", std::to_string(i) + pad).ok());
  EXPECT_EQ(sender.sent() + sender.dropped() + sender.pending(), static_cast<uint64_t>(kCount));
  if (GetParam() == Kind::kInproc) {
    // Nobody reads: ZeroMQ took the first 4 (2 + 2), the queue holds the newest 3.
    EXPECT_EQ(sender.sent(), 4u);
    EXPECT_EQ(sender.pending(), 3u);
    EXPECT_EQ(sender.dropped(), static_cast<uint64_t>(kCount - 7));
  }
  // The worker catches up.
  std::vector<int> got;
  Deadline deadline(10000ms);
  while (got.empty() || got.back() != kCount - 1) {
    ASSERT_TRUE(sender.Flush().ok());
    auto r = Receive(p.bound, 20ms);
    if (!r.ok()) {
      ASSERT_EQ(r.status().code(), StatusCode::kDeadlineExceeded);
      ASSERT_FALSE(deadline.Expired()) << "stalled after " << got.size() << " messages";
      continue;
    }
    got.push_back(Seq(*r));
  }
  EXPECT_TRUE(sender.FlushUntil(Deadline(1000ms)).ok());
  EXPECT_EQ(sender.pending(), 0u);
  EXPECT_EQ(got.size() + sender.dropped(), static_cast<size_t>(kCount));
  for (size_t i = 1; i < got.size(); ++i) EXPECT_LT(got[i - 1], got[i]);
  if (GetParam() == Kind::kInproc) {
    // What ZeroMQ had taken, then the newest three: the dropped ones are the
    // oldest that were not yet handed over.
    EXPECT_EQ(got, (std::vector<int>{0, 1, 2, 3, kCount - 3, kCount - 2, kCount - 1}));
  }
}

TEST(Curve, KeyPairs) {
  auto a = GenerateCurveKeyPair();
  ASSERT_TRUE(a.ok()) << a.status().ToString();
  EXPECT_EQ(a->public_key.size(), 40u);
  EXPECT_TRUE(IsZ85Key(a->public_key));
  EXPECT_TRUE(IsZ85Key(a->secret_key));
  EXPECT_FALSE(IsZ85Key("short"));
  EXPECT_FALSE(IsZ85Key(std::string(40, '"')));  // '"' is not a Z85 character
  auto pub = CurvePublicKey(a->secret_key);
  ASSERT_TRUE(pub.ok());
  EXPECT_EQ(*pub, a->public_key);
  auto b = GenerateCurveKeyPair();
  ASSERT_TRUE(b.ok());
  EXPECT_NE(a->secret_key, b->secret_key);
  EXPECT_TRUE(CurveOptions::Server(*a).Validate().ok());
  EXPECT_TRUE(CurveOptions::Client(*b, a->public_key).Validate().ok());
  EXPECT_THAT(CurveOptions::Client(*b, "").Validate().message(), HasSubstr("server_public_key"));
}

struct CurveRoom {
  CurveKeyPair server_keys;
  zmq::socket_t pub;
  std::string endpoint;
};
CurveRoom MakeCurveServer() {
  CurveRoom room;
  room.server_keys = GenerateCurveKeyPair().value();
  SocketOptions o;
  o.curve = CurveOptions::Server(room.server_keys);
  room.pub = Bind(zmq::socket_type::pub, "tcp://127.0.0.1:*", o).value();
  room.endpoint = LastEndpoint(room.pub);
  return room;
}

// Publishes until the subscriber gets a message or the budget runs out.
bool Delivered(zmq::socket_t& pub, zmq::socket_t& sub, std::chrono::milliseconds budget) {
  Deadline deadline(budget);
  while (!deadline.Expired()) {
    if (!SendBytes(pub, "mesh", "frame").ok()) return false;
    auto r = Receive(sub, 10ms);
    if (r.ok()) return r->topic == "mesh" && r->bytes() == "frame";
  }
  return false;
}

TEST(Curve, HandshakeWithRightServerKeyDelivers) {
  CurveRoom room = MakeCurveServer();
  SocketOptions o;
  o.curve = CurveOptions::Client(GenerateCurveKeyPair().value(), room.server_keys.public_key);
  auto sub = Connect(zmq::socket_type::sub, room.endpoint, o);
  ASSERT_TRUE(sub.ok()) << sub.status().ToString();
  EXPECT_TRUE(Delivered(room.pub, *sub, 5000ms));
}

TEST(Curve, WrongServerKeyOrPlainClientGetsNothing) {
  CurveRoom room = MakeCurveServer();
  SocketOptions wrong;
  wrong.curve = CurveOptions::Client(GenerateCurveKeyPair().value(), GenerateCurveKeyPair().value().public_key);
  auto bad = Connect(zmq::socket_type::sub, room.endpoint, wrong);
  ASSERT_TRUE(bad.ok());
  auto plain = Connect(zmq::socket_type::sub, room.endpoint);
  ASSERT_TRUE(plain.ok());
  EXPECT_FALSE(Delivered(room.pub, *bad, 600ms));
  EXPECT_FALSE(Delivered(room.pub, *plain, 300ms));
  // The server itself is fine: a client with the right key gets through.
  SocketOptions right;
  right.curve = CurveOptions::Client(GenerateCurveKeyPair().value(), room.server_keys.public_key);
  auto good = Connect(zmq::socket_type::sub, room.endpoint, right);
  ASSERT_TRUE(good.ok());
  EXPECT_TRUE(Delivered(room.pub, *good, 5000ms));
}

}  // namespace
}  // namespace hullcast::transport
