// kill -9 of a recorder mid-session (issue 6, acceptance 5: "loses at most
// one frame"): a forked child runs the real Recorder; the parent publishes
// mesh frames at the room rate (25 fps) and SIGKILLs the child between two
// frames (a seeded point of the period). The recording must open, with its
// (stale) index, and hold a gap-free, byte-identical prefix of the published
// frames missing at most the last one published before the kill.
// Own executable: the child is forked before this process touches ZeroMQ.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <random>
#include <thread>

#include <gtest/gtest.h>
#include <zmq.hpp>

#include "core/clock.h"
#include "core/transport.h"
#include "server/recorder.h"
#include "synthetic_mesh.h"

namespace hullcast::server {
namespace {
namespace fs = std::filesystem;

TEST(RecordingCrash, KillNineLosesAtMostTheFrameInFlight) {
  const std::string dir = (fs::temp_directory_path() / ("hullcast_rec_crash_" + std::to_string(::getpid()))).string();
  fs::remove_all(dir);
  int pipefd[2];
  ASSERT_EQ(::pipe(pipefd), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::close(pipefd[1]);
    char buf[256] = {};
    ssize_t n = 0, got = 0;
    while ((n = ::read(pipefd[0], buf + got, sizeof(buf) - 1 - got)) > 0) got += n;
    RecorderOptions ro;
    ro.mesh_endpoint = std::string(buf, static_cast<size_t>(got));
    ro.out_dir = dir;
    ro.writer.index_every = 10;
    Recorder recorder(ro);
    std::atomic<bool> stop{false};
    (void)recorder.Run(stop, 60);
    ::_exit(3);  // only reached if the parent failed to kill us
  }
  ::close(pipefd[0]);
  auto pub = transport::Bind(zmq::socket_type::xpub, "tcp://127.0.0.1:*");
  ASSERT_TRUE(pub.ok());
  const std::string ep = transport::LastEndpoint(*pub);
  ASSERT_EQ(::write(pipefd[1], ep.data(), ep.size()), static_cast<ssize_t>(ep.size()));
  ::close(pipefd[1]);
  auto sub = transport::ReceiveFrames(*pub, Deadline(std::chrono::seconds(20)));
  ASSERT_TRUE(sub.ok()) << "recorder did not subscribe";

  std::vector<std::string> sent;
  auto publish = [&](int i) {
    auto frame = testing::SyntheticMeshFrame(i, WallNanos(), testing::SyntheticBody(i, 20, 30));
    sent.push_back(frame.SerializeAsString());
    ASSERT_TRUE(transport::SendBytes(*pub, "mesh", sent.back()).ok());
  };
  // 25 fps for 3.4 s (several index rewrites, index_every = 10), then the
  // kill at a seeded point between two frames: how long the last frame had
  // before the kill varies; at most that one frame may be in flight.
  constexpr int kFrames = 85;  // not a multiple of index_every: the tail is recovered by the scan
  const auto period = std::chrono::milliseconds(40);
  std::mt19937 rng(6);
  const auto kill_after = std::chrono::milliseconds(2 + rng() % 36);
  auto next = std::chrono::steady_clock::now();
  for (int i = 0; i < kFrames; ++i) {
    std::this_thread::sleep_until(next);  // pacing the source at 25 fps
    publish(i);
    next += period;
  }
  std::this_thread::sleep_for(kill_after);  // where in the period the kill lands
  ASSERT_EQ(::kill(child, SIGKILL), 0);
  int wstatus = 0;
  ASSERT_EQ(::waitpid(child, &wstatus, 0), child);
  ASSERT_TRUE(WIFSIGNALED(wstatus) && WTERMSIG(wstatus) == SIGKILL);

  auto r = RecordingReader::Open(dir);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_TRUE(r->summary().index_found);
  EXPECT_GE(r->summary().from_index + 11, sent.size());  // index rewritten every 10 records
  const size_t lost = sent.size() - std::min(sent.size(), r->size());
  std::printf("recording after kill -9 (%lld ms after the last frame): %zu of %zu published frames, %zu lost, "
              "%llu from index, %llu recovered by scan, %llu bytes discarded\n",
              static_cast<long long>(kill_after.count()), r->size(), sent.size(), lost,
              static_cast<unsigned long long>(r->summary().from_index),
              static_cast<unsigned long long>(r->summary().recovered),
              static_cast<unsigned long long>(r->summary().discarded_bytes));
  EXPECT_LE(lost, 1u) << "a kill -9 may lose only the frame in flight";
  ASSERT_LE(r->size(), sent.size());
  for (size_t i = 0; i < r->size(); ++i) {
    auto rec = r->Read(i);
    ASSERT_TRUE(rec.ok()) << rec.status().ToString();
    EXPECT_EQ(rec->frame_id, i);
    ASSERT_EQ(rec->payload, sent[i]) << i;
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace hullcast::server
