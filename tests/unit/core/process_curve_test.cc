// InstallProcessCurve is process-wide, so it has a test binary of its own.
#include <chrono>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/config.h"
#include "core/transport.h"

namespace hullcast::transport {
namespace {

using namespace std::chrono_literals;
using ::testing::HasSubstr;

// Publishes until the subscriber gets a message or the budget runs out.
bool Delivered(zmq::socket_t& pub, zmq::socket_t& sub, std::chrono::milliseconds budget) {
  Deadline deadline(budget);
  while (!deadline.Expired()) {
    if (!SendBytes(pub, "mesh", "frame").ok()) return false;
    if (auto r = Receive(sub, 10ms); r.ok()) return r->topic == "mesh" && r->bytes() == "frame";
  }
  return false;
}

SecurityConfig RoomKeys() {
  const CurveKeyPair server = GenerateCurveKeyPair().value();
  SecurityConfig s;
  s.server_public_key = server.public_key;
  s.server_secret_key = server.secret_key;
  return s;
}

TEST(CurveFor, ByAttachDirection) {
  auto none = CurveFor(SecurityConfig{}, Attach::kBind);
  ASSERT_TRUE(none.ok());
  EXPECT_FALSE(none->has_value());
  const SecurityConfig keys = RoomKeys();
  auto server = CurveFor(keys, Attach::kBind);
  ASSERT_TRUE(server.ok() && server->has_value());
  EXPECT_TRUE((*server)->server);
  auto client = CurveFor(keys, Attach::kConnect);
  ASSERT_TRUE(client.ok() && client->has_value());
  EXPECT_FALSE((*client)->server);
  EXPECT_EQ((*client)->server_public_key, keys.server_public_key);
  // A client host may lack the server's secret; it cannot bind.
  SecurityConfig client_only = keys;
  client_only.server_secret_key.clear();
  EXPECT_TRUE(CurveFor(client_only, Attach::kConnect).ok());
  EXPECT_THAT(CurveFor(client_only, Attach::kBind).status().message(), HasSubstr("server_secret_key"));
  SecurityConfig broken = keys;
  broken.server_public_key = "not a key";
  EXPECT_FALSE(CurveFor(broken, Attach::kConnect).ok());
  EXPECT_FALSE(InstallProcessCurve(broken).ok());
}

// Two "daemons" of one room, each made with plain SocketOptions after the
// process-wide install: their tcp link is CURVE (a plain peer hears nothing),
// and inproc stays plain.
TEST(ProcessCurve, EveryTcpSocketUsesTheRoomKeys) {
  // A plain publisher made before the install stays plain.
  auto plain_pub = Bind(zmq::socket_type::pub, "tcp://127.0.0.1:*");
  ASSERT_TRUE(plain_pub.ok());

  ASSERT_TRUE(InstallProcessCurve(RoomKeys()).ok());
  auto pub = Bind(zmq::socket_type::pub, "tcp://127.0.0.1:*");
  ASSERT_TRUE(pub.ok()) << pub.status().ToString();
  auto sub = Connect(zmq::socket_type::sub, LastEndpoint(*pub));
  ASSERT_TRUE(sub.ok()) << sub.status().ToString();
  EXPECT_TRUE(Delivered(*pub, *sub, 5000ms));

  // A CURVE client cannot talk to the plain publisher.
  auto sub_to_plain = Connect(zmq::socket_type::sub, LastEndpoint(*plain_pub));
  ASSERT_TRUE(sub_to_plain.ok());
  EXPECT_FALSE(Delivered(*plain_pub, *sub_to_plain, 300ms));

  // A socket with explicit options keeps them: a plain client of the CURVE
  // publisher would need curve set; here an explicit wrong server key fails.
  SocketOptions wrong;
  wrong.curve = CurveOptions::Client(GenerateCurveKeyPair().value(), GenerateCurveKeyPair()->public_key);
  auto sub_wrong = Connect(zmq::socket_type::sub, LastEndpoint(*pub), wrong);
  ASSERT_TRUE(sub_wrong.ok());
  EXPECT_FALSE(Delivered(*pub, *sub_wrong, 300ms));

  // inproc is plain and works.
  auto ipub = Bind(zmq::socket_type::pub, "inproc://process-curve");
  auto isub = Connect(zmq::socket_type::sub, "inproc://process-curve");
  ASSERT_TRUE(ipub.ok() && isub.ok());
  EXPECT_TRUE(Delivered(*ipub, *isub, 5000ms));

  // Without keys the install turns CURVE off again.
  ASSERT_TRUE(InstallProcessCurve(SecurityConfig{}).ok());
  auto sub_plain = Connect(zmq::socket_type::sub, LastEndpoint(*plain_pub));
  ASSERT_TRUE(sub_plain.ok());
  EXPECT_TRUE(Delivered(*plain_pub, *sub_plain, 5000ms));
}

}  // namespace
}  // namespace hullcast::transport
