// hullcast serve / monitor as processes: exit codes, output, signals.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <csignal>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <thread>

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>

#include "core/transport.h"
#include "proto/messages.h"
#include "server/recording_format.h"
#include "tests/unit/server/http_test_client.h"
#include "tests/unit/server/synthetic_mesh.h"

extern char** environ;

namespace hullcast::server {
namespace {

using ::testing::HasSubstr;

// A child process with stdout+stderr on a pipe.
struct Child {
  pid_t pid = -1;
  int out = -1;
  std::string output;

  static Child Spawn(const std::vector<std::string>& args) {
    Child c;
    int fds[2];
    if (pipe(fds) != 0) return c;
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, fds[1], 1);
    posix_spawn_file_actions_adddup2(&actions, fds[1], 2);
    posix_spawn_file_actions_addclose(&actions, fds[0]);
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    if (posix_spawn(&c.pid, args[0].c_str(), &actions, nullptr, argv.data(), environ) != 0) c.pid = -1;
    posix_spawn_file_actions_destroy(&actions);
    close(fds[1]);
    c.out = fds[0];
    return c;
  }
  // Reads available output until `pred(output)` or the deadline.
  template <typename Pred>
  bool ReadUntil(std::chrono::milliseconds budget, Pred pred) {
    Deadline d(budget);
    while (!d.Expired()) {
      if (pred(output)) return true;
      fd_set set;
      FD_ZERO(&set);
      FD_SET(out, &set);
      timeval tv{0, 50000};
      if (select(out + 1, &set, nullptr, nullptr, &tv) > 0) {
        char buf[4096];
        const ssize_t n = read(out, buf, sizeof buf);
        if (n <= 0) return pred(output);
        output.append(buf, n);
      }
    }
    return pred(output);
  }
  int Wait() {
    ReadUntil(std::chrono::seconds(30), [](const std::string&) { return false; });
    int status = 0;
    waitpid(pid, &status, 0);
    close(out);
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  }
};

TEST(MonitorCli, BadEndpointFailsWithAMessage) {
  Child c = Child::Spawn({HULLCAST_EXE, "monitor", "--endpoint", "tcp://127.0.0.1"});
  ASSERT_GT(c.pid, 0);
  EXPECT_EQ(c.Wait(), 2);
  EXPECT_THAT(c.output, HasSubstr("hullcast monitor:"));
  EXPECT_THAT(c.output, HasSubstr("tcp://127.0.0.1"));
}

TEST(MonitorCli, CountsJsonMessagesAndExitsZero) {
  auto pub = transport::Bind(zmq::socket_type::pub, "tcp://127.0.0.1:*");
  ASSERT_TRUE(pub.ok());
  Child c = Child::Spawn({HULLCAST_EXE, "monitor", "--endpoint", transport::LastEndpoint(pub.value()), "--topic",
                          "mesh", "--count", "5", "--json", "--timeout", "30"});
  ASSERT_GT(c.pid, 0);
  const TriangleMesh mesh = testing::SyntheticBody(0, 6, 8);
  uint64_t id = 0;
  // Publish until the monitor has printed its five lines (slow joiner).
  c.ReadUntil(std::chrono::seconds(30), [&](const std::string& out) {
    (void)transport::Send(pub.value(), "mesh", testing::SyntheticMeshFrame(++id, WallNanos(), mesh));
    return std::count(out.begin(), out.end(), '\n') >= 5;
  });
  EXPECT_EQ(c.Wait(), 0) << c.output;
  std::istringstream lines(c.output);
  std::string line;
  int n = 0;
  while (std::getline(lines, line)) {
    EXPECT_THAT(line, HasSubstr("\"topic\":\"mesh\""));
    EXPECT_THAT(line, HasSubstr("\"end_to_end\":"));
    ++n;
  }
  EXPECT_EQ(n, 5);
}

TEST(ServeCli, ServesAndStopsOnSigterm) {
  auto upstream = transport::Bind(zmq::socket_type::pub, "tcp://127.0.0.1:*");
  ASSERT_TRUE(upstream.ok());
  const std::string config_path = std::string(HULLCAST_BINARY_DIR) + "/server_cli_test.yaml";
  {
    std::ofstream f(config_path);
    f << "room: cli-test\nendpoints:\n  mesh_pub: " << transport::LastEndpoint(upstream.value())
      << "\n  track_pub: tcp://127.0.0.1:1\n  health_pub: tcp://127.0.0.1:1\n"
      << "  client_pub: tcp://127.0.0.1:*\n  http: http://127.0.0.1:0\n"
      << "  control: tcp://127.0.0.1:*\n  capture_control: tcp://127.0.0.1:*\n"
      << "cameras: []\nserver: {client_queue: 2}\n";
  }
  Child c = Child::Spawn({HULLCAST_EXE, "serve", "--config", config_path});
  ASSERT_GT(c.pid, 0);
  ASSERT_TRUE(c.ReadUntil(std::chrono::seconds(30), [](const std::string& out) {
    return out.find("native clients") != std::string::npos;
  })) << c.output;
  const size_t at = c.output.find("viewer http://127.0.0.1:");
  ASSERT_NE(at, std::string::npos) << c.output;
  const int port = std::atoi(c.output.c_str() + at + std::string("viewer http://127.0.0.1:").size());
  ASSERT_GT(port, 0);
  auto metrics = testing::HttpRequest(static_cast<uint16_t>(port), "GET", "/metrics");
  EXPECT_EQ(metrics.status, 200u);
  EXPECT_THAT(metrics.body, HasSubstr("hullcast_gateway_ws_clients 0"));
  EXPECT_EQ(testing::HttpRequest(static_cast<uint16_t>(port), "GET", "/").status, 200u);
  kill(c.pid, SIGTERM);
  EXPECT_EQ(c.Wait(), 0) << c.output;
  EXPECT_THAT(c.output, HasSubstr("hullcast serve: stopped"));
}

// Issue 6 acceptance 6 (control): `hullcast serve` runs the control API on a
// real ROUTER socket. A wrong token gets an error reply (and a log line), the
// right one works, malformed bytes get an error reply; the viewer's record
// button (/api/record) goes through the same API with the configured token.
TEST(ServeCli, ControlApiChecksTheTokenOverARealSocket) {
  namespace fs = std::filesystem;
  auto upstream = transport::Bind(zmq::socket_type::pub, "tcp://127.0.0.1:*");
  auto health = transport::Bind(zmq::socket_type::pub, "tcp://127.0.0.1:*");
  ASSERT_TRUE(upstream.ok() && health.ok());
  const fs::path dir = fs::path(HULLCAST_BINARY_DIR) / "server_cli_control";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string config_path = (dir / "room.yaml").string();
  {
    std::ofstream f(config_path);
    f << "room: ctl-test\nendpoints:\n  mesh_pub: " << transport::LastEndpoint(upstream.value())
      << "\n  track_pub: tcp://127.0.0.1:1\n  health_pub: " << transport::LastEndpoint(health.value())
      << "\n  client_pub: tcp://127.0.0.1:*\n  http: http://127.0.0.1:0\n"
      << "  control: tcp://127.0.0.1:*\n  capture_control: tcp://127.0.0.1:*\n"
      << "security: {control_token: right-token}\ncameras: []\n"
      << "server: {recordings_dir: '" << (dir / "recordings").string() << "'}\n";
  }
  Child c = Child::Spawn({HULLCAST_EXE, "serve", "--config", config_path});
  ASSERT_GT(c.pid, 0);
  ASSERT_TRUE(c.ReadUntil(std::chrono::seconds(30), [](const std::string& out) {
    return out.find("hullcast serve: viewer") != std::string::npos &&
           out.find("\n", out.find("hullcast serve: viewer")) != std::string::npos;
  })) << c.output;
  auto field = [&](const std::string& key) {
    const size_t at = c.output.find(key);
    if (at == std::string::npos) return std::string();
    const size_t start = at + key.size();
    return c.output.substr(start, c.output.find_first_of(" )\n", start) - start);
  };
  const std::string control_ep = field("control API ");
  const std::string capture_ep = field("capture commands on ");
  const int port = std::atoi(field("hullcast serve: viewer http://127.0.0.1:").c_str());
  ASSERT_EQ(control_ep.rfind("tcp://127.0.0.1:", 0), 0u) << c.output;
  ASSERT_GT(port, 0) << c.output;

  auto dealer = transport::Connect(zmq::socket_type::dealer, control_ep);
  ASSERT_TRUE(dealer.ok());
  uint64_t next_id = 0;
  auto call_bytes = [&](const std::string& bytes) {
    std::vector<zmq::message_t> frames;
    frames.emplace_back(bytes.data(), bytes.size());
    EXPECT_TRUE(transport::SendFrames(dealer.value(), frames).ok());
    auto reply = transport::ReceiveFrames(dealer.value(), Deadline(std::chrono::seconds(10)));
    v1::ControlReply r;
    EXPECT_TRUE(reply.ok()) << "no reply";
    if (reply.ok() && reply->size() == 1) {
      EXPECT_TRUE(r.ParseFromArray(reply->front().data(), static_cast<int>(reply->front().size())));
    }
    return r;
  };
  auto call = [&](v1::ControlRequest req, const std::string& token) {
    req.set_schema_version(proto::kSchemaVersion);
    req.set_token(token);
    req.set_request_id(++next_id);
    auto r = call_bytes(req.SerializeAsString());
    EXPECT_EQ(r.request_id(), next_id);
    return r;
  };
  v1::ControlRequest list;
  list.mutable_list_cameras();
  // Wrong token: an error reply, PermissionDenied.
  auto refused = call(list, "wrong-token");
  EXPECT_FALSE(refused.ok());
  EXPECT_EQ(refused.status_code(), static_cast<uint32_t>(StatusCode::kPermissionDenied));
  EXPECT_FALSE(refused.error().empty());
  EXPECT_FALSE(call(list, "").ok());
  // Malformed bytes: an error reply, the server stays up.
  auto garbage = call_bytes(std::string("\xff\xff\xff\x01not a request", 17));
  EXPECT_FALSE(garbage.ok());
  EXPECT_FALSE(garbage.error().empty());
  // Right token: cameras from the health stream.
  v1::Health h;
  h.set_schema_version(proto::kSchemaVersion);
  h.set_source("capture-test");
  h.add_cameras()->set_id("cam05");
  h.mutable_cameras(0)->set_up(true);
  v1::ControlReply cams;
  const Deadline seen(std::chrono::seconds(15));
  while (!seen.Expired()) {
    ASSERT_TRUE(transport::Send(health.value(), "health", h).ok());
    cams = call(list, "right-token");
    ASSERT_TRUE(cams.ok()) << cams.error();
    if (cams.cameras().health_size() > 0) break;
  }
  ASSERT_EQ(cams.cameras().health_size(), 1);
  EXPECT_EQ(cams.cameras().health(0).id(), "cam05");
  EXPECT_TRUE(cams.cameras().health(0).up());
  // Exposure cannot change at run time: said so.
  v1::ControlRequest exposure;
  exposure.mutable_set_exposure()->set_camera_id("cam05");
  exposure.mutable_set_exposure()->set_exposure_us(1000);
  auto exp_reply = call(exposure, "right-token");
  EXPECT_FALSE(exp_reply.ok());
  EXPECT_THAT(exp_reply.error(), HasSubstr("not supported"));
  // learn_background reaches the capture side.
  transport::SocketOptions so;
  so.subscriptions = {"control.all"};
  auto capture_sub = transport::Connect(zmq::socket_type::sub, capture_ep, so);
  ASSERT_TRUE(capture_sub.ok());
  v1::ControlRequest learn;
  learn.mutable_learn_background();
  bool forwarded = false;
  const Deadline fwd(std::chrono::seconds(15));
  while (!forwarded && !fwd.Expired()) {
    ASSERT_TRUE(call(learn, "right-token").ok());
    forwarded = transport::ReceiveMessage<v1::ControlRequest>(capture_sub.value(), std::chrono::milliseconds(100)).ok();
  }
  EXPECT_TRUE(forwarded);

  // The record button: /api/record through the gateway (token added by serve).
  auto start = testing::HttpRequest(static_cast<uint16_t>(port), "POST", "/api/record", "{\"action\":\"start\"}");
  ASSERT_EQ(start.status, 200u) << start.body;
  EXPECT_THAT(start.body, HasSubstr("\"ok\":true"));
  EXPECT_THAT(start.body, HasSubstr((dir / "recordings" / "ctl-test-").string()));
  const TriangleMesh mesh = testing::SyntheticBody(0, 6, 8);
  for (int i = 1; i <= 5; ++i) {
    ASSERT_TRUE(transport::Send(upstream.value(), "mesh", testing::SyntheticMeshFrame(i, WallNanos(), mesh)).ok());
    std::this_thread::sleep_for(std::chrono::milliseconds(40));  // pacing the source
  }
  auto again = testing::HttpRequest(static_cast<uint16_t>(port), "POST", "/api/record", "{\"action\":\"start\"}");
  EXPECT_EQ(again.status, 409u) << again.body;  // already recording
  // Keep publishing until the recorder has joined and recorded something.
  uint64_t messages = 0;
  std::string stop_body;
  const Deadline rec(std::chrono::seconds(15));
  for (int i = 6; !rec.Expired(); ++i) {
    ASSERT_TRUE(transport::Send(upstream.value(), "mesh", testing::SyntheticMeshFrame(i, WallNanos(), mesh)).ok());
    std::this_thread::sleep_for(std::chrono::milliseconds(40));  // pacing the source
    std::error_code ec;
    bool has_records = false;
    for (const auto& e : fs::recursive_directory_iterator(dir / "recordings", ec))
      if (e.is_regular_file() && e.file_size() > 0) has_records = true;
    if (has_records && i > 10) break;
  }
  auto stop = testing::HttpRequest(static_cast<uint16_t>(port), "POST", "/api/record", "{\"action\":\"stop\"}");
  ASSERT_EQ(stop.status, 200u) << stop.body;
  const size_t m = stop.body.find("\"messages\":");
  ASSERT_NE(m, std::string::npos) << stop.body;
  messages = std::strtoull(stop.body.c_str() + m + 11, nullptr, 10);
  EXPECT_GT(messages, 0u) << stop.body;
  // /api/control: protobuf JSON, malformed JSON is a 400.
  auto json_list = testing::HttpRequest(static_cast<uint16_t>(port), "POST", "/api/control", "{\"list_cameras\":{}}");
  EXPECT_EQ(json_list.status, 200u) << json_list.body;
  EXPECT_THAT(json_list.body, HasSubstr("cam05"));
  EXPECT_EQ(testing::HttpRequest(static_cast<uint16_t>(port), "POST", "/api/control", "{nope").status, 400u);

  kill(c.pid, SIGTERM);
  EXPECT_EQ(c.Wait(), 0) << c.output;
  // Refusals are logged.
  EXPECT_THAT(c.output, HasSubstr("refused: wrong or missing token"));
  EXPECT_THAT(c.output, HasSubstr("malformed request"));
  EXPECT_THAT(c.output, HasSubstr("refused 2"));
}

TEST(ServeCli, BadConfigIsAnError) {
  const std::string config_path = std::string(HULLCAST_BINARY_DIR) + "/server_cli_bad.yaml";
  {
    std::ofstream f(config_path);
    f << "server: {no_such_key: 1}\n";
  }
  Child c = Child::Spawn({HULLCAST_EXE, "serve", "--config", config_path});
  ASSERT_GT(c.pid, 0);
  EXPECT_EQ(c.Wait(), 2);
  EXPECT_THAT(c.output, HasSubstr("no_such_key"));
}

}  // namespace
}  // namespace hullcast::server
