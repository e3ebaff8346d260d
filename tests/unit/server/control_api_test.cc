// Control API (issue 6): wrong token refused, malformed bytes and envelopes
// answered with errors (counted), start/stop recording records the mesh
// stream, list_cameras reflects the health stream, camera commands are
// forwarded to the capture side without the token.
#include <atomic>
#include <filesystem>
#include <random>
#include <thread>

#include <gtest/gtest.h>
#include <zmq.hpp>

#include "core/clock.h"
#include "core/transport.h"
#include "proto/messages.h"
#include "server/control.h"
#include "synthetic_mesh.h"

namespace hullcast::server {
namespace {
namespace fs = std::filesystem;
using namespace std::chrono_literals;

class ControlApiTest : public ::testing::Test {
 protected:
  void SetUp() override {
    mesh_pub_ = std::move(*transport::Bind(zmq::socket_type::xpub, "tcp://127.0.0.1:*"));
    health_pub_ = std::move(*transport::Bind(zmq::socket_type::pub, "tcp://127.0.0.1:*"));
    ControlOptions o;
    o.control_endpoint = "tcp://127.0.0.1:*";
    o.capture_command_endpoint = "tcp://127.0.0.1:*";
    o.token = "s3cret";
    o.health_endpoint = transport::LastEndpoint(health_pub_);
    o.mesh_endpoint = transport::LastEndpoint(mesh_pub_);
    server_ = std::make_unique<ControlServer>(o);
    ASSERT_TRUE(server_->Open().ok());
    thread_ = std::thread([this] { run_status_ = server_->Run(stop_); });
    client_ = std::move(*transport::Connect(zmq::socket_type::dealer, server_->control_endpoint()));
  }
  void TearDown() override {
    stop_ = true;
    thread_.join();
    EXPECT_TRUE(run_status_.ok());
  }
  v1::ControlReply Call(const std::string& bytes) {
    zmq::message_t m(bytes.data(), bytes.size());
    client_.send(m, zmq::send_flags::none);
    auto frames = transport::ReceiveFrames(client_, Deadline(10s));
    EXPECT_TRUE(frames.ok());
    v1::ControlReply r;
    if (frames.ok() && frames->size() == 1) {
      EXPECT_TRUE(r.ParseFromArray(frames->front().data(), static_cast<int>(frames->front().size())));
      EXPECT_TRUE(proto::Validate(r).ok()) << proto::Validate(r).ToString();
    }
    return r;
  }
  v1::ControlReply Call(v1::ControlRequest req, const std::string& token = "s3cret") {
    req.set_schema_version(proto::kSchemaVersion);
    req.set_token(token);
    req.set_request_id(++next_id_);
    auto r = Call(req.SerializeAsString());
    EXPECT_EQ(r.request_id(), next_id_);
    return r;
  }

  zmq::socket_t mesh_pub_, health_pub_, client_;
  std::unique_ptr<ControlServer> server_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  Status run_status_;
  uint64_t next_id_ = 0;
};

TEST_F(ControlApiTest, WrongTokenIsRefused) {
  v1::ControlRequest req;
  req.mutable_list_cameras();
  for (const std::string token : {"wrong", "", "s3cre", "s3cret!"}) {
    auto r = Call(req, token);
    EXPECT_FALSE(r.ok()) << token;
    EXPECT_EQ(r.status_code(), static_cast<uint32_t>(StatusCode::kPermissionDenied));
  }
  EXPECT_TRUE(Call(req).ok());
  const auto c = server_->counters();
  EXPECT_EQ(c.refused, 4u);
  EXPECT_EQ(c.ok, 1u);
}

TEST_F(ControlApiTest, MalformedRequestsGetErrorReplies) {
  auto r = Call(std::string("\xff\xff\xff\x01garbage", 11));
  EXPECT_FALSE(r.ok());
  EXPECT_FALSE(r.error().empty());
  v1::ControlRequest none;  // right token, no command
  EXPECT_FALSE(Call(none).ok());
  v1::ControlRequest bad;
  bad.mutable_set_exposure()->set_camera_id("cam1");
  bad.mutable_set_exposure()->set_exposure_us(-5);
  EXPECT_EQ(Call(bad).status_code(), static_cast<uint32_t>(StatusCode::kInvalidArgument));
  // Three frames with a non-empty middle: not a DEALER or REQ envelope.
  zmq::message_t a("x", 1), b("y", 1);
  client_.send(a, zmq::send_flags::sndmore);
  client_.send(b, zmq::send_flags::none);
  auto frames = transport::ReceiveFrames(client_, Deadline(10s));
  ASSERT_TRUE(frames.ok());
  v1::ControlReply e;
  ASSERT_TRUE(e.ParseFromArray(frames->back().data(), static_cast<int>(frames->back().size())));
  EXPECT_FALSE(e.ok());
  EXPECT_EQ(server_->counters().malformed, 4u);
  // Random bytes never take the server down.
  std::mt19937 rng(3);
  for (int i = 0; i < 50; ++i) {
    std::string junk(rng() % 64, '\0');
    for (auto& ch : junk) ch = static_cast<char>(rng());
    (void)Call(junk);
  }
  v1::ControlRequest list;
  list.mutable_list_cameras();
  EXPECT_TRUE(Call(list).ok());
}

TEST_F(ControlApiTest, StartStopRecordingRecordsTheMeshStream) {
  const std::string dir = (fs::temp_directory_path() / ("hullcast_ctl_rec_" + std::to_string(::getpid()))).string();
  fs::remove_all(dir);
  v1::ControlRequest start;
  start.mutable_start_recording()->set_path(dir);
  auto r = Call(start);
  ASSERT_TRUE(r.ok()) << r.error();
  EXPECT_TRUE(r.recording().active());
  EXPECT_FALSE(Call(start).ok());  // already recording
  ASSERT_TRUE(transport::ReceiveFrames(mesh_pub_, Deadline(10s)).ok());  // recorder subscribed
  std::vector<std::string> sent;
  for (int i = 0; i < 10; ++i) {
    sent.push_back(testing::SyntheticMeshFrame(i, WallNanos(), testing::SyntheticBody(i, 8, 10)).SerializeAsString());
    ASSERT_TRUE(transport::SendBytes(mesh_pub_, "mesh", sent.back()).ok());
  }
  // Wait until the recording holds them, then stop.
  const Deadline d(10s);
  while (!d.Expired()) {
    auto rr = RecordingReader::Open(dir);
    if (rr.ok() && rr->size() == sent.size()) break;
    std::this_thread::sleep_for(2ms);  // polling interval inside the deadline
  }
  v1::ControlRequest stop;
  stop.mutable_stop_recording();
  auto s = Call(stop);
  ASSERT_TRUE(s.ok()) << s.error();
  EXPECT_FALSE(s.recording().active());
  EXPECT_EQ(s.recording().messages(), sent.size());
  auto rr = RecordingReader::Open(dir);
  ASSERT_TRUE(rr.ok());
  ASSERT_EQ(rr->size(), sent.size());
  for (size_t i = 0; i < sent.size(); ++i) EXPECT_EQ(rr->Read(i)->payload, sent[i]);
  EXPECT_FALSE(Call(stop).ok());  // not recording any more
  fs::remove_all(dir);
}

TEST_F(ControlApiTest, ListCamerasFromHealthAndForwardedCommands) {
  v1::Health h;
  h.set_schema_version(proto::kSchemaVersion);
  h.set_source("capture-a");
  auto* c = h.add_cameras();
  c->set_id("cam3");
  c->set_up(true);
  c->set_exposure_us(4000);
  v1::ControlRequest list;
  list.mutable_list_cameras();
  const Deadline d(10s);
  v1::ControlReply r;
  while (!d.Expired()) {
    ASSERT_TRUE(transport::Send(health_pub_, "health", h).ok());
    r = Call(list);
    if (r.cameras().health_size() > 0) break;
  }
  ASSERT_EQ(r.cameras().health_size(), 1);
  EXPECT_EQ(r.cameras().health(0).id(), "cam3");
  EXPECT_EQ(r.cameras().health(0).exposure_us(), 4000);

  transport::SocketOptions so;
  so.subscriptions = {"control.cam3", "control.all"};
  auto sub = transport::Connect(zmq::socket_type::sub, server_->capture_command_endpoint(), so);
  ASSERT_TRUE(sub.ok());
  // Exposure and gain cannot change on a running camera: a clear error, and
  // nothing goes to the capture side.
  v1::ControlRequest exp;
  exp.mutable_set_exposure()->set_camera_id("cam3");
  exp.mutable_set_exposure()->set_exposure_us(2500);
  auto er = Call(exp);
  EXPECT_FALSE(er.ok());
  EXPECT_EQ(er.status_code(), static_cast<uint32_t>(StatusCode::kFailedPrecondition));
  EXPECT_NE(er.error().find("not supported"), std::string::npos) << er.error();
  v1::ControlRequest gain;
  gain.mutable_set_gain()->set_camera_id("cam3");
  gain.mutable_set_gain()->set_gain_db(3);
  EXPECT_NE(Call(gain).error().find("not supported"), std::string::npos);
  // learn_background is forwarded (token cleared); repeat until the SUB has joined.
  v1::ControlRequest learn;
  learn.mutable_learn_background()->add_camera_ids("cam3");
  std::optional<transport::ReceivedMessage<v1::ControlRequest>> got;
  const Deadline d2(10s);
  while (!got && !d2.Expired()) {
    ASSERT_TRUE(Call(learn).ok());
    auto m = transport::ReceiveMessage<v1::ControlRequest>(*sub, 100ms);
    if (m.ok()) got = std::move(*m);
  }
  ASSERT_TRUE(got.has_value());
  EXPECT_EQ(got->topic, "control.all");
  EXPECT_TRUE(got->message.has_learn_background());
  EXPECT_EQ(got->message.learn_background().camera_ids(0), "cam3");
  EXPECT_TRUE(got->message.token().empty());
  EXPECT_GE(server_->counters().forwarded, 1u);
}

TEST(ControlOptions, FromConfig) {
  StudioConfig config = DefaultStudioConfig();
  config.security.control_token = "tok";
  const auto o = ControlOptions::FromConfig(config);
  EXPECT_EQ(o.control_endpoint, config.endpoints.control);
  EXPECT_EQ(o.token, "tok");
  EXPECT_EQ(o.health_endpoint, config.endpoints.health_pub);
  EXPECT_EQ(o.mesh_endpoint, config.endpoints.mesh_pub);
  EXPECT_EQ(o.capture_command_endpoint, config.endpoints.capture_control);
  EXPECT_TRUE(o.Validate().ok());
  ControlOptions bad = o;
  bad.control_endpoint.clear();
  EXPECT_FALSE(bad.Validate().ok());
}

}  // namespace
}  // namespace hullcast::server
