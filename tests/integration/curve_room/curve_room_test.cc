// A room spread over hosts carries CURVE keys in its config; every daemon then
// encrypts every ZeroMQ link. Here `hullcast track` runs as its own process on
// a keyed config: it must take MeshFrames from a CURVE publisher (as a client)
// and serve TrackFrames as a CURVE server — a subscriber with the room's keys
// gets them, one that trusts another server key gets nothing.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "core/clock.h"
#include "core/config.h"
#include "core/transport.h"
#include "proto/convert.h"
#include "proto/hullcast.pb.h"
#include "tests/unit/tracking/test_shapes.h"

extern char** environ;

namespace hullcast {
namespace {

using namespace std::chrono_literals;

// A loopback port nothing listens on right now (a plain POSIX socket: it is
// released at close, unlike a ZeroMQ socket whose I/O thread closes later).
int FreePort() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof(addr);
  if (bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0 ||
      getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len) != 0) {
    close(fd);
    return 0;
  }
  close(fd);
  return ntohs(addr.sin_port);
}

v1::MeshFrame Frame(uint64_t id) {
  const std::vector<tracking::testing::Capsule> parts = {
      {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0.5, 0, 0), 0.08, 0},
      {Eigen::Vector3d(0, 0.6, 0), Eigen::Vector3d(0.5, 0.6, 0), 0.08, 1}};
  v1::MeshFrame f;
  proto::MeshToProto(tracking::testing::MeshCapsuleUnion(parts, 0.04), &f);
  f.set_schema_version(proto::kSchemaVersion);
  f.set_frame_id(id);
  return f;
}

TEST(CurveRoom, TrackDaemonSpeaksCurveOnBothLinks) {
  const transport::CurveKeyPair server = transport::GenerateCurveKeyPair().value();
  const transport::CurveKeyPair client = transport::GenerateCurveKeyPair().value();
  SecurityConfig keys;
  keys.server_public_key = server.public_key;
  keys.server_secret_key = server.secret_key;
  keys.client_public_key = client.public_key;
  keys.client_secret_key = client.secret_key;
  keys.control_token = "t";

  // This process is "the recon host": its mesh PUB is a CURVE server.
  ASSERT_TRUE(transport::InstallProcessCurve(keys).ok());
  auto mesh_pub = transport::Bind(zmq::socket_type::pub, "tcp://127.0.0.1:*");
  ASSERT_TRUE(mesh_pub.ok()) << mesh_pub.status().ToString();
  const std::string mesh_endpoint = transport::LastEndpoint(*mesh_pub);
  const int track_port = FreePort();
  ASSERT_GT(track_port, 0);
  const std::string dir = std::string(HULLCAST_BINARY_DIR) + "/curve_room_test";
  std::filesystem::create_directories(dir);
  const std::string config_path = dir + "/room.yaml";
  {
    std::ofstream out(config_path);
    out << "endpoints:\n  mesh_pub: " << mesh_endpoint << "\n  track_pub: tcp://127.0.0.1:" << track_port
        << "\nsecurity:\n  server_public_key: '" << keys.server_public_key << "'\n  server_secret_key: '"
        << keys.server_secret_key << "'\n  client_public_key: '" << keys.client_public_key
        << "'\n  client_secret_key: '" << keys.client_secret_key << "'\n  control_token: t\n"
        << "tracking: {}\n";
  }

  const std::string exe = std::string(HULLCAST_BINARY_DIR) + "/app/hullcast";
  std::vector<std::string> args = {exe, "track", "--config", config_path};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  ASSERT_EQ(posix_spawn(&pid, exe.c_str(), nullptr, nullptr, argv.data(), environ), 0);

  transport::SocketOptions so;
  so.subscriptions = {"track"};
  auto sub = transport::Connect(zmq::socket_type::sub, "tcp://127.0.0.1:" + std::to_string(track_port), so);
  ASSERT_TRUE(sub.ok());
  transport::SocketOptions wrong = so;
  wrong.curve = transport::CurveOptions::Client(client, transport::GenerateCurveKeyPair()->public_key);
  auto impostor = transport::Connect(zmq::socket_type::sub, "tcp://127.0.0.1:" + std::to_string(track_port), wrong);
  ASSERT_TRUE(impostor.ok());

  // PUB/SUB join asynchronously and the daemon starts in its own time: resend
  // frames until a TrackFrame arrives.
  bool got = false;
  uint64_t id = 0;
  for (Deadline deadline(60s); !deadline.Expired() && !got; ++id) {
    ASSERT_TRUE(transport::Send(*mesh_pub, "mesh", Frame(id)).ok());
    auto r = transport::ReceiveMessage<v1::TrackFrame>(*sub, 250ms);
    got = r.ok() && r->topic == "track" && r->message.vertex_count() > 0;
    int status = 0;
    ASSERT_EQ(waitpid(pid, &status, WNOHANG), 0) << "hullcast track exited";
  }
  EXPECT_TRUE(got) << "no TrackFrame over CURVE within the deadline";
  // The impostor never completes a handshake, so it hears nothing.
  for (int k = 0; k < 4; ++k) ASSERT_TRUE(transport::Send(*mesh_pub, "mesh", Frame(id++)).ok());
  EXPECT_FALSE(transport::Receive(*impostor, 1000ms).ok());

  kill(pid, SIGTERM);
  int status = 0;
  waitpid(pid, &status, 0);
  EXPECT_TRUE(WIFEXITED(status)) << "hullcast track did not exit cleanly on SIGTERM";
}

}  // namespace
}  // namespace hullcast
