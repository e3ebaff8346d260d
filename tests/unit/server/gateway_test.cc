// Gateway routes and stream handling on loopback with ephemeral ports.
#include "server/gateway.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>

#include "core/transport.h"
#include "tests/unit/server/http_test_client.h"
#include "tests/unit/server/synthetic_mesh.h"
#include "tests/unit/server/ws_test_client.h"

namespace hullcast::server {
namespace {

using ::testing::HasSubstr;
using testing::HttpRequest;

template <typename Pred>
bool PollUntil(std::chrono::milliseconds budget, Pred pred) {
  Deadline d(budget);
  while (!d.Expired()) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));  // polling interval inside the deadline
  }
  return pred();
}

// A gateway on one upstream PUB carrying the mesh stream alone (no track,
// health or native-client sockets), HTTP on an ephemeral port: for tests that
// count mesh frames (the fixture subscribes twice to one PUB, which would
// count every frame twice).
struct MeshOnlyGateway {
  std::optional<zmq::socket_t> upstream;
  std::unique_ptr<Gateway> gateway;
};
Result<MeshOnlyGateway> StartMeshOnlyGateway() {
  HC_ASSIGN_OR_RETURN(zmq::socket_t pub, transport::Bind(zmq::socket_type::pub, "tcp://127.0.0.1:*"));
  MeshOnlyGateway g;
  g.upstream.emplace(std::move(pub));
  GatewayOptions o;
  o.mesh_endpoint = transport::LastEndpoint(*g.upstream);
  o.track_endpoint.clear();
  o.health_endpoint.clear();
  o.client_pub.clear();
  o.http_port = 0;
  o.io_threads = 1;
  HC_ASSIGN_OR_RETURN(g.gateway, Gateway::Start(o));
  return g;
}

class GatewayTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto pub = transport::Bind(zmq::socket_type::pub, "tcp://127.0.0.1:*");
    ASSERT_TRUE(pub.ok());
    upstream_.emplace(std::move(pub).value());
    GatewayOptions o;
    o.mesh_endpoint = transport::LastEndpoint(*upstream_);
    o.track_endpoint = o.mesh_endpoint;  // one upstream PUB carries every topic here
    o.health_endpoint.clear();
    o.client_pub = "tcp://127.0.0.1:*";
    o.http_port = 0;
    o.io_threads = 1;
    auto gw = Gateway::Start(o);
    ASSERT_TRUE(gw.ok()) << gw.status().ToString();
    gateway_ = std::move(gw).value();
  }
  void TearDown() override { gateway_.reset(); }

  std::optional<zmq::socket_t> upstream_;
  std::unique_ptr<Gateway> gateway_;
};

TEST_F(GatewayTest, ServesViewerAndRefusesTraversal) {
  const uint16_t port = gateway_->http_port();
  ASSERT_NE(port, 0);
  auto index = HttpRequest(port, "GET", "/");
  EXPECT_EQ(index.status, 200u);
  EXPECT_THAT(index.content_type, HasSubstr("text/html"));
  EXPECT_THAT(index.body, HasSubstr("id=\"frame-counter\""));
  EXPECT_THAT(index.body, HasSubstr("importmap"));
  auto js = HttpRequest(port, "GET", "/viewer.js");
  EXPECT_EQ(js.status, 200u);
  EXPECT_THAT(js.content_type, HasSubstr("javascript"));
  EXPECT_EQ(HttpRequest(port, "GET", "/../CMakeLists.txt").status, 400u);
  EXPECT_EQ(HttpRequest(port, "GET", "/vendor/three/package.json").status, 404u);
  EXPECT_EQ(HttpRequest(port, "GET", "/node_modules/three/package.json").status, 404u);
  EXPECT_EQ(HttpRequest(port, "GET", "/no-such-file.js").status, 404u);
  if (std::filesystem::exists(DefaultWebRoot() + "/node_modules/three/build/three.module.js")) {
    auto three = HttpRequest(port, "GET", "/vendor/three/build/three.module.js");
    EXPECT_EQ(three.status, 200u);
    EXPECT_THAT(three.content_type, HasSubstr("javascript"));
    EXPECT_EQ(HttpRequest(port, "GET", "/vendor/three/examples/jsm/controls/OrbitControls.js").status, 200u);
  }
}

TEST_F(GatewayTest, RecordAndControlAreNotAvailableWithoutAHandler) {
  const uint16_t port = gateway_->http_port();
  auto r = HttpRequest(port, "POST", "/api/record", "{\"action\":\"start\"}");
  EXPECT_EQ(r.status, 503u);
  EXPECT_THAT(r.body, HasSubstr("\"ok\":false"));
  EXPECT_THAT(r.body, HasSubstr("not available"));
  EXPECT_EQ(HttpRequest(port, "POST", "/api/control", "{}").status, 503u);
  EXPECT_EQ(HttpRequest(port, "GET", "/api/record").status, 405u);

  // The hook the control engineer plugs in; replies may come from another thread.
  gateway_->SetRecordHandler([](const HttpRequestInfo& req, HttpRespond respond) {
    std::thread([body = req.body, respond] { respond(200, "{\"ok\":true,\"echo\":" + body + "}"); }).detach();
  });
  r = HttpRequest(port, "POST", "/api/record", "{\"action\":\"stop\"}");
  EXPECT_EQ(r.status, 200u);
  EXPECT_EQ(r.body, "{\"ok\":true,\"echo\":{\"action\":\"stop\"}}");
}

TEST_F(GatewayTest, CalibrationJson) {
  Camera cam;
  cam.width = 640;
  cam.height = 480;
  cam.K << 500, 0, 320, 0, 500, 240, 0, 0, 1;
  cam.cam_from_world.translation = Eigen::Vector3d(0, 0, 3);
  gateway_->SetCalibration("room-a", {{"cam00", cam}});
  auto r = HttpRequest(gateway_->http_port(), "GET", "/calibration.json");
  EXPECT_EQ(r.status, 200u);
  EXPECT_THAT(r.body, HasSubstr("\"room\":\"room-a\""));
  EXPECT_THAT(r.body, HasSubstr("\"id\":\"cam00\",\"width\":640,\"height\":480,\"K\":[500,0,320,0,500,240,0,0,1]"));
  EXPECT_THAT(r.body, HasSubstr("\"t\":[0,0,3]"));
}

TEST_F(GatewayTest, MeshReachesWebSocketAndNativeClientsMalformedIsDropped) {
  auto native = transport::Connect(zmq::socket_type::sub, gateway_->client_pub_endpoint());
  ASSERT_TRUE(native.ok());
  testing::WsClientPool pool(1);
  auto raw = pool.Add(gateway_->http_port(), "raw");
  auto draco = pool.Add(gateway_->http_port(), "draco");
  ASSERT_TRUE(raw.ok() && draco.ok());
  ASSERT_TRUE(PollUntil(std::chrono::seconds(5), [&] { return gateway_->counters().ws_clients == 2; }));

  const TriangleMesh mesh = testing::SyntheticBody(0, 12, 16);
  uint64_t id = 0;
  bool native_got = false;
  // Slow joiner: publish until both ends have seen a frame.
  ASSERT_TRUE(PollUntil(std::chrono::seconds(10), [&] {
    EXPECT_TRUE(transport::Send(*upstream_, "mesh", testing::SyntheticMeshFrame(++id, WallNanos(), mesh)).ok());
    EXPECT_TRUE(transport::SendBytes(*upstream_, "mesh", "garbage").ok());
    auto r = transport::TryReceive(native.value());
    if (r.ok() && r.value().has_value()) {
      EXPECT_EQ(r.value()->topic, "mesh");
      auto f = proto::ParseMessage<proto::v1::MeshFrame>(r.value()->bytes());
      EXPECT_TRUE(f.ok());
      native_got = true;
    }
    // The garbage after a frame is read after that frame reached the clients:
    // wait for its count too, not only for the meshes.
    return native_got && pool.MeshCount(0) > 0 && pool.MeshCount(1) > 0 && gateway_->counters().malformed > 0;
  }));
  const auto c = gateway_->counters();
  EXPECT_GT(c.malformed, 0u);
  EXPECT_GT(c.mesh_received, 0u);
  EXPECT_EQ(c.encode_errors, 0u);
  auto raw_rec = pool.Snapshot(0), draco_rec = pool.Snapshot(1);
  EXPECT_EQ(raw_rec.bad_messages, 0u);
  EXPECT_GE(raw_rec.text_messages, 1u);  // the hello
  EXPECT_THAT(raw_rec.last_text, HasSubstr("\"type\":\"hello\""));
  EXPECT_LT(draco_rec.bytes[0], raw_rec.bytes[0]);

  auto metrics = HttpRequest(gateway_->http_port(), "GET", "/metrics");
  EXPECT_EQ(metrics.status, 200u);
  EXPECT_THAT(metrics.content_type, HasSubstr("version=0.0.4"));
  EXPECT_THAT(metrics.body, HasSubstr("hullcast_gateway_ws_clients 2\n"));
  EXPECT_THAT(metrics.body, HasSubstr("hullcast_gateway_stream_received_total{stream=\"mesh\"}"));
  EXPECT_THAT(metrics.body, HasSubstr("hullcast_gateway_encode_seconds_count{encoding=\"draco\"}"));
  EXPECT_THAT(metrics.body, HasSubstr("hullcast_stage_latency_seconds_bucket{stage=\"recon\",le=\"0.02\"}"));
}

TEST_F(GatewayTest, TrackFramesReachWebSocketClients) {
  testing::WsClientPool pool(1);
  ASSERT_TRUE(pool.Add(gateway_->http_port()).ok());
  ASSERT_TRUE(PollUntil(std::chrono::seconds(5), [&] { return gateway_->counters().ws_clients == 1; }));
  proto::v1::TrackFrame t;
  t.set_schema_version(proto::kSchemaVersion);
  t.set_frame_id(5);
  t.set_vertex_count(0);
  ASSERT_TRUE(PollUntil(std::chrono::seconds(10), [&] {
    EXPECT_TRUE(transport::Send(*upstream_, "track", t).ok());
    return gateway_->counters().track_received > 0 && gateway_->counters().ws_sent >= 2;
  }));
}

// Gap notice: a mesh frame whose previous_frame_id is not the id before it
// tells the clients that the room dropped the frames in between.
TEST(GatewayGaps, GapNoticeBeforeAFrameAfterUpstreamDrops) {
  auto room = StartMeshOnlyGateway();
  ASSERT_TRUE(room.ok()) << room.status().ToString();
  std::optional<zmq::socket_t>& upstream_ = room->upstream;
  std::unique_ptr<Gateway>& gateway_ = room->gateway;
  testing::WsClientPool pool(1);
  ASSERT_TRUE(pool.Add(gateway_->http_port(), "raw").ok());
  ASSERT_TRUE(PollUntil(std::chrono::seconds(5), [&] { return gateway_->counters().ws_clients == 1; }));
  const TriangleMesh mesh = testing::SyntheticBody(0, 8, 8);
  // Slow joiner: consecutive frames until the client has one (no notice).
  uint64_t id = 100;
  ASSERT_TRUE(PollUntil(std::chrono::seconds(10), [&] {
    proto::v1::MeshFrame f = testing::SyntheticMeshFrame(++id, WallNanos(), mesh);
    f.set_previous_frame_id(id - 1);
    EXPECT_TRUE(transport::Send(*upstream_, "mesh", f).ok());
    return pool.MeshCount(0) > 0;
  }));
  EXPECT_EQ(gateway_->counters().mesh_gaps, 0u);
  proto::v1::MeshFrame f = testing::SyntheticMeshFrame(id + 4, WallNanos(), mesh);
  f.set_previous_frame_id(id);  // ids id+1 .. id+3 dropped upstream
  ASSERT_TRUE(transport::Send(*upstream_, "mesh", f).ok());
  ASSERT_TRUE(PollUntil(std::chrono::seconds(5), [&] {
    return pool.Snapshot(0).last_text.find("\"type\":\"gap\"") != std::string::npos;
  }));
  EXPECT_EQ(pool.Snapshot(0).last_text, "{\"type\":\"gap\",\"frame_id\":" + std::to_string(id + 4) +
                                            ",\"previous_frame_id\":" + std::to_string(id) + ",\"missing\":3}");
  EXPECT_EQ(gateway_->counters().mesh_gaps, 1u);
  EXPECT_EQ(gateway_->counters().mesh_gap_frames, 3u);
  auto metrics = HttpRequest(gateway_->http_port(), "GET", "/metrics");
  EXPECT_THAT(metrics.body, HasSubstr("hullcast_gateway_mesh_gap_frames_total 3\n"));
}

// Mesh frames are counted by hull: an empty one (nothing in view, EPVH's
// closed flag false) is not a "not closed" one (proto/hull_kind.h).
TEST(GatewayHulls, EmptyHullsAreCountedApartFromNotClosedOnes) {
  auto room = StartMeshOnlyGateway();
  ASSERT_TRUE(room.ok()) << room.status().ToString();
  std::optional<zmq::socket_t>& upstream = room->upstream;
  std::unique_ptr<Gateway>& gateway = room->gateway;
  const TriangleMesh mesh = testing::SyntheticBody(0, 8, 8);
  // Slow joiner: closed frames until one arrives.
  uint64_t id = 0;
  ASSERT_TRUE(PollUntil(std::chrono::seconds(10), [&] {
    EXPECT_TRUE(transport::Send(*upstream, "mesh", testing::SyntheticMeshFrame(++id, WallNanos(), mesh)).ok());
    return gateway->counters().mesh_received > 0;
  }));
  proto::v1::MeshFrame empty = testing::SyntheticMeshFrame(++id, WallNanos(), TriangleMesh());
  empty.mutable_stats()->set_closed(false);
  proto::v1::MeshFrame open = testing::SyntheticMeshFrame(++id, WallNanos(), mesh);
  open.mutable_stats()->set_manifold(false);
  ASSERT_TRUE(transport::Send(*upstream, "mesh", empty).ok());
  ASSERT_TRUE(transport::Send(*upstream, "mesh", empty).ok());
  ASSERT_TRUE(transport::Send(*upstream, "mesh", open).ok());
  // One PUB, in order: once the last (not closed) frame is in, so is every
  // frame before it, whatever the slow-joiner loop left in flight.
  ASSERT_TRUE(PollUntil(std::chrono::seconds(10), [&] { return gateway->counters().mesh_not_closed > 0; }));
  const uint64_t closed = gateway->counters().mesh_received - 3;
  EXPECT_GT(closed, 0u);
  EXPECT_EQ(gateway->counters().mesh_empty, 2u);
  EXPECT_EQ(gateway->counters().mesh_not_closed, 1u);
  auto metrics = HttpRequest(gateway->http_port(), "GET", "/metrics");
  EXPECT_THAT(metrics.body, HasSubstr("hullcast_gateway_mesh_frames_total{hull=\"empty\"} 2\n"));
  EXPECT_THAT(metrics.body, HasSubstr("hullcast_gateway_mesh_frames_total{hull=\"not_closed\"} 1\n"));
  EXPECT_THAT(metrics.body, HasSubstr("hullcast_gateway_mesh_frames_total{hull=\"closed\"} " + std::to_string(closed) + "\n"));
}

TEST(GatewayOptions, FromConfigAndValidation) {
  auto config = DefaultStudioConfig();
  auto o = GatewayOptions::FromConfig(config);
  ASSERT_TRUE(o.ok()) << o.status().ToString();
  EXPECT_EQ(o.value().http_address, "127.0.0.1");
  EXPECT_EQ(o.value().http_port, 8080);
  EXPECT_EQ(o.value().mesh_endpoint, "tcp://127.0.0.1:7120");
  EXPECT_EQ(o.value().client_pub, "tcp://127.0.0.1:7200");
  config.server = YAML::Load("{client_queue: 8, io_threads: 3}");
  o = GatewayOptions::FromConfig(config);
  ASSERT_TRUE(o.ok());
  EXPECT_EQ(o.value().client_queue, 8u);
  EXPECT_EQ(o.value().io_threads, 3);
  config.server = YAML::Load("{client_qeue: 8}");
  o = GatewayOptions::FromConfig(config);
  ASSERT_FALSE(o.ok());
  EXPECT_THAT(o.status().message(), HasSubstr("client_qeue"));
  config.server = YAML::Node();
  config.endpoints.http = "127.0.0.1";
  EXPECT_FALSE(GatewayOptions::FromConfig(config).ok());
  GatewayOptions bad;
  bad.io_threads = 0;
  EXPECT_FALSE(bad.Validate().ok());
}

TEST(GatewayStart, PortInUseIsAnError) {
  GatewayOptions o;
  o.mesh_endpoint = "tcp://127.0.0.1:1";
  o.track_endpoint.clear();
  o.health_endpoint.clear();
  o.client_pub.clear();
  o.http_port = 0;
  auto first = Gateway::Start(o);
  ASSERT_TRUE(first.ok());
  o.http_port = first.value()->http_port();
  auto second = Gateway::Start(o);
  // SO_REUSEADDR does not allow two listeners on one port.
  EXPECT_FALSE(second.ok());
}

}  // namespace
}  // namespace hullcast::server
