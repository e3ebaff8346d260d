// `hullcast recon` as three processes (DESIGN.md §1: each stage can run as its
// own process): --role sequencer, --role worker --workers 2, --role assembler,
// from one studio config whose endpoints are ipc:// sockets in a temporary
// directory (no ports to collide) and whose calibration is a studio
// calibration file written from the simulator's cameras. Simulated views go
// in, ordered MeshFrames come out, partial frames are flagged, and SIGTERM
// stops every process with exit code 0.
#include <signal.h>
#include <spawn.h>
#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <thread>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <zmq.h>

#include "core/calibration_io.h"
#include "core/clock.h"
#include "core/transport.h"
#include "proto/convert.h"
#include "recon/contours.h"
#include "simulator/studio.h"

extern char** environ;

namespace hullcast {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

constexpr int kFrames = 16;
constexpr int kWithheldFrom = 12;  // cam03 withheld from here on

class Process {
 public:
  Process(const std::vector<std::string>& args, const std::string& log_path) {
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&actions, 1, 2);
    if (posix_spawn(&pid_, argv[0], &actions, nullptr, argv.data(), environ) != 0) pid_ = -1;
    posix_spawn_file_actions_destroy(&actions);
  }
  ~Process() {
    if (pid_ > 0 && !exited_) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
  }
  bool started() const { return pid_ > 0; }
  bool Running() {
    if (exited_) return false;
    int status = 0;
    if (::waitpid(pid_, &status, WNOHANG) == pid_) {
      exited_ = true;
      status_ = status;
    }
    return !exited_;
  }
  // SIGTERM, then the exit status (-1 when it did not exit within the budget).
  int Terminate(std::chrono::milliseconds budget) {
    if (Running()) ::kill(pid_, SIGTERM);
    Deadline d(budget);
    while (Running() && !d.Expired()) std::this_thread::sleep_for(10ms);  // polling interval
    if (!exited_) return -1;
    return WIFEXITED(status_) ? WEXITSTATUS(status_) : 128 + WTERMSIG(status_);
  }

 private:
  pid_t pid_ = -1;
  bool exited_ = false;
  int status_ = 0;
};

std::string ReadFile(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(ReconCli, ThreeProcessesFromOneConfig) {
  const fs::path dir = fs::temp_directory_path() / ("hullcast_recon_cli_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);

  sim::SimOptions so;
  so.motion = "handshake";
  so.num_cameras = 8;
  auto studio = sim::Studio::Create(so);
  ASSERT_TRUE(studio.ok()) << studio.status().ToString();
  const auto& ids = (*studio)->camera_ids();
  std::vector<CameraCalibration> calibration;
  for (int c = 0; c < 8; ++c) calibration.push_back({ids[c], (*studio)->cameras()[c]});
  ASSERT_TRUE(WriteStudioCalibration((dir / "calibration.yaml").string(), calibration).ok());

  auto ep = [&](const char* name) { return "ipc://" + (dir / name).string(); };
  std::ofstream cfg(dir / "studio.yaml");
  cfg << "room: recon-cli-test\nframe_rate: 25\ncalibration: " << (dir / "calibration.yaml").string() << "\n"
      << "endpoints:\n  capture_pub: " << ep("capture") << "\n  assembler_push: " << ep("assembler")
      << "\n  sequencer_pull: " << ep("sequencer") << "\n  mesh_pub: " << ep("mesh") << "\n"
      << "cameras:\n";
  for (const auto& id : ids) cfg << "  - {id: " << id << ", backend: sim, host: local}\n";
  cfg << "hosts:\n  - {name: local, address: 127.0.0.1}\n"
      << "recon:\n  min_cameras: 6\n  deadline_ms: 200\n  max_wait_ms: 1500\n  worker_queue: 8\n"
      << "  summary_interval_s: 1\n";
  cfg.close();

  const std::string exe = HULLCAST_BINARY_DIR "/app/hullcast";
  const std::string config = (dir / "studio.yaml").string();
  Process sequencer({exe, "recon", "--config", config, "--role", "sequencer"}, (dir / "sequencer.log").string());
  Process workers({exe, "recon", "--config", config, "--role", "worker", "--workers", "2"},
                  (dir / "workers.log").string());
  Process assembler({exe, "recon", "--config", config, "--role", "assembler"}, (dir / "assembler.log").string());
  ASSERT_TRUE(sequencer.started() && workers.started() && assembler.started());

  // The mesh subscriber: wait for its connection handshake (socket monitor),
  // so no MeshFrame is published before the subscription is in place.
  auto sub = transport::Connect(zmq::socket_type::sub, ep("mesh"), transport::SocketOptions{.subscriptions = {"mesh"}});
  ASSERT_TRUE(sub.ok()) << sub.status().ToString();
  ASSERT_EQ(zmq_socket_monitor(static_cast<void*>(*sub), "inproc://recon-cli-mon", ZMQ_EVENT_HANDSHAKE_SUCCEEDED), 0);
  {
    zmq::socket_t mon(transport::Context(), zmq::socket_type::pair);
    mon.connect("inproc://recon-cli-mon");
    auto event = transport::ReceiveFrames(mon, Deadline(30s));
    ASSERT_TRUE(event.ok()) << "mesh PUB never came up: " << event.status().ToString() << "\n"
                            << ReadFile(dir / "sequencer.log");
  }
  // The capture side binds capture_pub, as the capture daemon does; an
  // XPUB, to see the assembler's subscription first.
  auto pub = transport::Bind(zmq::socket_type::xpub, ep("capture"));
  ASSERT_TRUE(pub.ok()) << pub.status().ToString();
  {
    auto s = transport::ReceiveFrames(*pub, Deadline(30s));
    ASSERT_TRUE(s.ok()) << "assembler never subscribed\n" << ReadFile(dir / "assembler.log");
  }

  std::vector<v1::MeshFrame> got;
  auto receive_one = [&](std::chrono::milliseconds budget) {
    auto r = transport::ReceiveMessage<v1::MeshFrame>(*sub, budget);
    if (r.ok()) got.push_back(std::move(r->message));
    return r.ok();
  };
  // Views are rendered before any is sent: a frame's views must arrive
  // within the assembler's deadline, as a trigger's do.
  std::vector<std::vector<v1::SilhouetteFrame>> frames(kFrames);
  for (int f = 0; f < kFrames; ++f) {
    for (int c = 0; c < 8; ++c) {
      if (f >= kWithheldFrom && ids[c] == "cam03") continue;
      cv::Mat mask;
      ASSERT_TRUE((*studio)->RenderMask(f, c, &mask).ok());
      auto contours = recon::ExtractContours(mask);
      ASSERT_TRUE(contours.ok());
      v1::SilhouetteFrame v;
      v.set_schema_version(proto::kSchemaVersion);
      v.set_camera_id(ids[c]);
      v.set_camera_index(static_cast<uint32_t>(c));
      v.set_frame_id(static_cast<uint64_t>(f));
      v.set_width(static_cast<uint32_t>(mask.cols));
      v.set_height(static_cast<uint32_t>(mask.rows));
      proto::SilhouetteToProto(contours->silhouette, &v);
      frames[f].push_back(std::move(v));
    }
  }
  const Deadline overall(90s);
  for (int f = 0; f < kFrames; ++f) {
    while (got.size() + 4 <= static_cast<size_t>(f) && !overall.Expired()) receive_one(200ms);
    for (auto& v : frames[f]) {
      v.set_receive_wall_ns(WallNanos());
      v.set_publish_wall_ns(WallNanos());
      ASSERT_TRUE(transport::Send(*pub, v.camera_id(), v).ok());
    }
  }
  while (got.size() < static_cast<size_t>(kFrames) && !overall.Expired()) receive_one(200ms);

  ASSERT_EQ(got.size(), static_cast<size_t>(kFrames)) << ReadFile(dir / "workers.log");
  for (int f = 0; f < kFrames; ++f) {
    EXPECT_EQ(got[f].frame_id(), static_cast<uint64_t>(f));
    EXPECT_EQ(got[f].stats().partial(), f >= kWithheldFrom);
    EXPECT_EQ(got[f].stats().camera_count(), f >= kWithheldFrom ? 7u : 8u);
    EXPECT_GT(got[f].faces_size(), 300);
  }

  EXPECT_EQ(assembler.Terminate(10s), 0);
  EXPECT_EQ(workers.Terminate(10s), 0);
  EXPECT_EQ(sequencer.Terminate(10s), 0);
  const std::string alog = ReadFile(dir / "assembler.log");
  EXPECT_NE(alog.find("[hullcast.recon]"), std::string::npos) << alog;
  EXPECT_NE(alog.find("complete " + std::to_string(kWithheldFrom) + ", partial " +
                      std::to_string(kFrames - kWithheldFrom)),
            std::string::npos)
      << alog;
  const std::string slog = ReadFile(dir / "sequencer.log");
  EXPECT_NE(slog.find("published " + std::to_string(kFrames)), std::string::npos) << slog;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace hullcast
