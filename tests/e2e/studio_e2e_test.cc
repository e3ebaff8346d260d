// E2E (issue 6, acceptance 2 and 6): `hullcast studio --frames 500` brings up
// sim --serve, capture, recon, (track) and serve as supervised processes; a
// native ZeroMQ client on the gateway's client endpoint receives >= 95 % of the
// mesh frames, in order, and the trigger-to-client latency is printed from the
// per-stage timestamps. The room uses its own loopback addresses and ports
// (17100-17109, 127.0.0.30-37) so it does not collide with another room on
// this host.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include <gtest/gtest.h>

#include "core/clock.h"
#include "core/transport.h"
#include "proto/messages.h"
#include "tests/e2e/e2e_room.h"

namespace hullcast {
namespace {

namespace fs = std::filesystem;

constexpr int kFrames = 500;

using e2e::Percentile;
using e2e::RoomYaml;
using e2e::Spawn;

TEST(StudioE2E, NativeClientReceivesFramesInOrder) {
  const fs::path dir = fs::path(HULLCAST_BINARY_DIR) / "e2e-studio";
  fs::create_directories(dir);
  const std::string config = (dir / "room.yaml").string();
  std::ofstream(config) << RoomYaml(17100, 30, (dir / "backgrounds").string());
  const std::string log = (dir / "studio.log").string();

  transport::SocketOptions so;
  so.subscriptions = {"mesh"};
  so.recv_hwm = 10000;
  auto sub = transport::Connect(zmq::socket_type::sub, "tcp://127.0.0.1:17106", so);
  ASSERT_TRUE(sub.ok()) << sub.status().ToString();

  const std::string exe = std::string(HULLCAST_BINARY_DIR) + "/app/hullcast";
  const pid_t studio = Spawn({exe, "studio", "--config", config, "--frames", std::to_string(kFrames),
                              "--timeout", "240"}, log);
  ASSERT_GT(studio, 0);

  std::vector<uint64_t> ids;
  std::vector<double> latency_ms;
  int status = 0;
  bool exited = false;
  const Deadline deadline(std::chrono::seconds(300));
  while (!deadline.Expired()) {
    auto r = transport::Receive(sub.value(), std::chrono::milliseconds(100));
    if (r.ok()) {
      const int64_t now = WallNanos();
      auto frame = proto::ParseMessage<v1::MeshFrame>(r.value().bytes());
      ASSERT_TRUE(frame.ok()) << frame.status().ToString();
      ids.push_back(frame.value().frame_id());
      if (frame.value().times().trigger_wall_ns() > 0) {
        latency_ms.push_back((now - frame.value().times().trigger_wall_ns()) * 1e-6);
      }
    }
    if (!exited && waitpid(studio, &status, WNOHANG) == studio) exited = true;
    if (exited && !r.ok()) break;  // studio gone and nothing left in flight
  }
  if (!exited) {
    kill(studio, SIGTERM);
    waitpid(studio, &status, 0);
  }
  std::ifstream in(log);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string out = ss.str();
  ASSERT_TRUE(exited) << "studio did not finish; log tail:\n" << out.substr(out.size() > 4000 ? out.size() - 4000 : 0);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0)
      << "studio exit status " << status << "; log tail:\n" << out.substr(out.size() > 4000 ? out.size() - 4000 : 0);
  EXPECT_NE(out.find("viewer: http://127.0.0.1:17108/"), std::string::npos) << "the viewer URL was not printed";

  std::smatch m;
  int published = 0;
  if (std::regex_search(out, m, std::regex(R"(studio: (\d+) mesh frames)"))) published = std::stoi(m[1]);
  EXPECT_GE(published, kFrames);
  EXPECT_GE(ids.size(), static_cast<size_t>(0.95 * kFrames)) << "client received " << ids.size() << " of " << published;
  EXPECT_TRUE(std::is_sorted(ids.begin(), ids.end())) << "frames out of order";
  EXPECT_EQ(std::adjacent_find(ids.begin(), ids.end()), ids.end()) << "a frame id arrived twice";
  std::printf("e2e: client received %zu frames of %d published; trigger-to-client latency p50 %.1f ms, p99 %.1f ms\n",
              ids.size(), published, Percentile(latency_ms, 0.5), Percentile(latency_ms, 0.99));
}

}  // namespace
}  // namespace hullcast
