// E2E (issue 6, acceptance 6, restart): `hullcast studio` runs the room; once
// mesh frames reach a native client, one recon worker and then the capture
// daemon are killed with SIGKILL (pids from the studio's --state-file). The
// supervisor must restart each, and mesh frames must resume with increasing
// frame ids within a deadline. After the capture restart the silhouettes must
// still be right: the restarted daemon reuses the background models learnt
// from the empty stage (relearning from the live stage would take the actors
// into the background and the hulls would shrink or vanish), so the meshes
// after the restart have vertex counts like those before it.
//
// Own ports and loopback addresses (17300-17309, 127.0.0.20-27); SERIAL. The
// room's frame ids follow the wall clock (capture.frame_id_origin: wall) so a
// restarted capture daemon continues the sequence instead of starting at 0.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <regex>

#include <gtest/gtest.h>

#include "core/clock.h"
#include "core/transport.h"
#include "proto/messages.h"
#include "tests/e2e/e2e_room.h"

namespace hullcast {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

constexpr int kBasePort = 17300;
constexpr int kFirstAddress = 20;
// Frames asked for in each phase. Few: on a loaded 2-core machine the room
// runs at a few frames per second (cameras lose frames when the simulator
// renders late); what this test checks is that the stream comes back.
constexpr size_t kFramesPerPhase = 10;

struct ChildState {
  pid_t pid = -1;
  int restarts = -1;
  bool running = false;
};

// The supervisor's state file: {"children":[{"name":"capture","pid":123,...},...]}
ChildState FindChild(const std::string& json, const std::string& name) {
  ChildState c;
  std::smatch m;
  const std::regex re("\\{\"name\":\"" + name +
                      "\",\"pid\":(-?\\d+),\"running\":(true|false),\"restarts\":(\\d+)");
  if (std::regex_search(json, m, re)) {
    c.pid = std::stoi(m[1]);
    c.running = m[2] == "true";
    c.restarts = std::stoi(m[3]);
  }
  return c;
}

struct Frame {
  uint64_t id;
  size_t vertices;
};

class Client {
 public:
  explicit Client(zmq::socket_t* socket) : socket_(socket) {}
  // Receives for up to `budget`; stops early once `n` frames with id > `after`
  // have arrived since the call. Returns those frames.
  std::vector<Frame> Collect(uint64_t after, size_t n, std::chrono::milliseconds budget) {
    std::vector<Frame> got;
    const Deadline d(budget);
    while (!d.Expired() && got.size() < n) {
      auto r = transport::Receive(*socket_, 100ms);
      if (!r.ok()) continue;
      auto frame = proto::ParseMessage<v1::MeshFrame>(r.value().bytes());
      if (!frame.ok()) {
        ++bad;
        continue;
      }
      const Frame f{frame->frame_id(), static_cast<size_t>(frame->vertices_size() / 3)};
      all.push_back(f);
      if (f.id > after) got.push_back(f);
    }
    return got;
  }
  uint64_t last_id() const { return all.empty() ? 0 : all.back().id; }
  std::vector<Frame> all;
  int bad = 0;

 private:
  zmq::socket_t* socket_;
};

size_t MedianVertices(const std::vector<Frame>& frames) {
  std::vector<size_t> v;
  for (const auto& f : frames) v.push_back(f.vertices);
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

TEST(StudioRestartE2E, KilledWorkerAndCaptureAreRestartedAndTheStreamResumes) {
  const fs::path dir = fs::path(HULLCAST_BINARY_DIR) / "e2e-studio-restart";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string config = (dir / "room.yaml").string();
  std::ofstream(config) << e2e::RoomYaml(kBasePort, kFirstAddress, (dir / "backgrounds").string(),
                                         "frame_id_origin: wall");
  const std::string log = (dir / "studio.log").string();
  const std::string state = (dir / "state.json").string();

  transport::SocketOptions so;
  so.subscriptions = {"mesh"};
  so.recv_hwm = 10000;
  auto sub = transport::Connect(zmq::socket_type::sub, "tcp://127.0.0.1:" + std::to_string(kBasePort + 6), so);
  ASSERT_TRUE(sub.ok()) << sub.status().ToString();

  const std::string exe = std::string(HULLCAST_BINARY_DIR) + "/app/hullcast";
  const pid_t studio = e2e::Spawn({exe, "studio", "--config", config, "--state-file", state, "--timeout", "300"}, log);
  ASSERT_GT(studio, 0);
  struct StopStudio {
    pid_t pid;
    ~StopStudio() {
      if (pid > 0 && waitpid(pid, nullptr, WNOHANG) == 0) {
        kill(pid, SIGTERM);
        waitpid(pid, nullptr, 0);
      }
    }
  } stop_studio{studio};
  auto log_tail = [&] { return e2e::Tail(e2e::ReadFile(log)); };

  Client client(&sub.value());
  // Phase 0: the room runs (start-up, background learning on the empty stage,
  // whose remaining frames give empty hulls), until the actors are in.
  std::vector<Frame> before;
  const Deadline actors_in(240s);
  while (before.size() < kFramesPerPhase * 2 && !actors_in.Expired()) {
    for (const auto& f : client.Collect(client.last_id(), 1, 1s))
      if (f.vertices > 0) before.push_back(f);
  }
  ASSERT_GE(before.size(), kFramesPerPhase * 2) << "no non-empty mesh frames from the room; log tail:\n"
                                                << log_tail();
  const size_t median_before = MedianVertices(before);

  // A recon worker: SIGKILL, restarted, frames keep coming in order.
  const ChildState worker = FindChild(e2e::ReadFile(state), "recon-worker-0");
  ASSERT_GT(worker.pid, 0) << e2e::ReadFile(state);
  ASSERT_EQ(kill(worker.pid, SIGKILL), 0);
  const uint64_t id_at_worker_kill = client.last_id();
  const Deadline worker_back(30s);
  ChildState w2;
  while (!worker_back.Expired()) {
    w2 = FindChild(e2e::ReadFile(state), "recon-worker-0");
    if (w2.running && w2.pid != worker.pid && w2.restarts >= 1) break;
    (void)client.Collect(client.last_id(), 1000, 100ms);  // keep draining while polling
  }
  ASSERT_TRUE(w2.running && w2.pid != worker.pid && w2.restarts >= 1)
      << "recon-worker-0 was not restarted: " << e2e::ReadFile(state) << "\nlog tail:\n" << log_tail();
  auto after_worker = client.Collect(client.last_id(), kFramesPerPhase, 90s);
  ASSERT_GE(after_worker.size(), kFramesPerPhase) << "stream did not resume after the worker restart; log tail:\n"
                                                  << log_tail();
  EXPECT_GT(after_worker.front().id, id_at_worker_kill);

  // The capture daemon: SIGKILL, restarted without relearning, frames resume.
  const ChildState capture = FindChild(e2e::ReadFile(state), "capture");
  ASSERT_GT(capture.pid, 0) << e2e::ReadFile(state);
  ASSERT_EQ(kill(capture.pid, SIGKILL), 0);
  (void)client.Collect(client.last_id(), 1000, 300ms);  // what was in flight
  const uint64_t id_at_capture_kill = client.last_id();
  const int64_t killed_at = MonotonicNanos();
  // The first frame after the restart (the daemon reopens 8 cameras), then
  // some more; generous deadlines for a loaded machine.
  auto after_capture = client.Collect(id_at_capture_kill, 1, 90s);
  const double resume_s = (MonotonicNanos() - killed_at) * 1e-9;
  if (!after_capture.empty()) {
    auto more = client.Collect(after_capture.back().id, kFramesPerPhase - 1, 90s);
    after_capture.insert(after_capture.end(), more.begin(), more.end());
  }
  const ChildState c2 = FindChild(e2e::ReadFile(state), "capture");
  const std::string out = e2e::ReadFile(log);
  EXPECT_TRUE(c2.running && c2.pid != capture.pid && c2.restarts >= 1) << e2e::ReadFile(state);
  ASSERT_GE(after_capture.size(), kFramesPerPhase)
      << "stream did not resume after the capture restart; log tail:\n" << e2e::Tail(out);
  EXPECT_NE(out.find("capture restart: reusing the background models"), std::string::npos) << e2e::Tail(out);
  EXPECT_EQ(out.find("learning from the live stage"), std::string::npos);

  // Frame ids increase across both restarts (in order, no repeats).
  std::vector<uint64_t> ids;
  for (const auto& f : client.all) ids.push_back(f.id);
  EXPECT_TRUE(std::is_sorted(ids.begin(), ids.end())) << "frames out of order";
  EXPECT_EQ(std::adjacent_find(ids.begin(), ids.end()), ids.end()) << "a frame id arrived twice";
  EXPECT_EQ(client.bad, 0);

  // Silhouettes after the capture restart: hulls as big as before (the
  // handshake keeps both actors in view), none empty.
  const size_t median_after = MedianVertices(after_capture);
  size_t empty = 0;
  for (const auto& f : after_capture) empty += f.vertices == 0;
  std::printf("restart e2e: %zu frames before (median %zu vertices); worker restarted, %zu frames after; capture "
              "restarted, first frame %.1f s after the kill, %zu frames (median %zu vertices, %zu empty)\n",
              before.size(), median_before, after_worker.size(), resume_s, after_capture.size(), median_after, empty);
  // Hull sizes vary with the pose (762 vs 1456 median vertices in one run, 696
  // vs 966 in another); a background relearnt with the actors on stage leaves
  // only slivers of motion in the silhouettes, and the hulls shrink to
  // fragments or vanish.
  EXPECT_LE(empty, after_capture.size() / 10);
  EXPECT_GE(median_after, median_before / 3);
  EXPECT_LE(median_after, median_before * 3);
  EXPECT_LT(resume_s, 90.0);

  // The control API of `hullcast serve` forwards learn_background to the
  // (restarted) capture daemon: cam00 relearns from its next 5 frames (the
  // live stage, so only now, at the end).
  auto dealer = transport::Connect(zmq::socket_type::dealer, "tcp://127.0.0.1:" + std::to_string(kBasePort + 7));
  ASSERT_TRUE(dealer.ok());
  v1::ControlRequest learn;
  learn.set_schema_version(proto::kSchemaVersion);
  learn.set_token("e2e-token");
  learn.mutable_learn_background()->add_camera_ids("cam00");
  learn.mutable_learn_background()->set_frames(5);
  bool learnt = false;
  const Deadline learn_deadline(30s);
  for (uint64_t id = 1; !learnt && !learn_deadline.Expired(); ++id) {
    learn.set_request_id(id);
    std::vector<zmq::message_t> frames;
    const std::string bytes = learn.SerializeAsString();
    frames.emplace_back(bytes.data(), bytes.size());
    ASSERT_TRUE(transport::SendFrames(dealer.value(), frames).ok());
    auto reply = transport::ReceiveFrames(dealer.value(), Deadline(10s));
    ASSERT_TRUE(reply.ok() && reply->size() == 1);
    v1::ControlReply r;
    ASSERT_TRUE(r.ParseFromArray(reply->front().data(), static_cast<int>(reply->front().size())));
    ASSERT_TRUE(r.ok()) << r.error();
    // The capture daemon's SUB may join after the first forward: repeat.
    const Deadline d(2s);
    while (!d.Expired() && !learnt) {
      (void)client.Collect(client.last_id(), 1000, 100ms);
      learnt = e2e::ReadFile(log).find("cam00: background learnt from 5 frames") != std::string::npos;
    }
  }
  EXPECT_TRUE(learnt) << "learn_background did not reach the capture daemon; log tail:\n" << log_tail();

  kill(studio, SIGTERM);
  int status = 0;
  ASSERT_EQ(waitpid(studio, &status, 0), studio);
  stop_studio.pid = -1;
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "studio exit status " << status << "\n" << log_tail();
}

}  // namespace
}  // namespace hullcast
