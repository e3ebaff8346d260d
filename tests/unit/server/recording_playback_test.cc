// Record then play back (issue 6, acceptance 5): 10 s of synthetic MeshFrames
// at 25 fps over tcp://127.0.0.1:* are recorded by the Recorder; the recording
// holds them byte-for-byte, and the Player publishes the same bytes under the
// same topic, in fast and in real-time mode.
#include <atomic>
#include <filesystem>
#include <thread>

#include <gtest/gtest.h>
#include <zmq.hpp>

#include "core/clock.h"
#include "core/transport.h"
#include "server/player.h"
#include "server/recorder.h"
#include "synthetic_mesh.h"

namespace hullcast::server {
namespace {
namespace fs = std::filesystem;

// XPUB sees the subscription frame, so the publisher knows the subscriber is
// connected before it sends (no slow-joiner loss, no fixed sleep).
bool WaitSubscribed(zmq::socket_t& xpub, std::chrono::milliseconds timeout) {
  auto frames = transport::ReceiveFrames(xpub, Deadline(timeout));
  return frames.ok() && !frames->empty() && frames->front().size() >= 1 &&
         static_cast<const char*>(frames->front().data())[0] == 1;
}

TEST(RecordingPlayback, TenSecondsAt25FpsRoundTripByteIdentical) {
  const std::string dir = (fs::temp_directory_path() / ("hullcast_rec_play_" + std::to_string(::getpid()))).string();
  fs::remove_all(dir);
  auto pub = transport::Bind(zmq::socket_type::xpub, "tcp://127.0.0.1:*");
  ASSERT_TRUE(pub.ok()) << pub.status().ToString();
  RecorderOptions ro;
  ro.mesh_endpoint = transport::LastEndpoint(*pub);
  ro.out_dir = dir;
  ro.writer.index_every = 25;
  Recorder recorder(ro);
  std::atomic<bool> stop{false};
  Status run_status;
  std::thread t([&] { run_status = recorder.Run(stop); });
  ASSERT_TRUE(WaitSubscribed(*pub, std::chrono::seconds(10)));

  constexpr int kFrames = 250;  // 10 s at 25 fps
  std::vector<std::string> sent;
  const int64_t start = MonotonicNanos();
  for (int i = 0; i < kFrames; ++i) {
    // Paced at 25 fps from a fixed start, as a live recon would publish.
    const int64_t due = start + int64_t{i} * 40'000'000;
    while (MonotonicNanos() < due) std::this_thread::sleep_for(std::chrono::microseconds(500));  // pacing the source
    const auto mesh = testing::SyntheticBody(i, 20, 30);
    auto frame = testing::SyntheticMeshFrame(100 + i, WallNanos(), mesh);
    sent.push_back(frame.SerializeAsString());
    ASSERT_TRUE(transport::SendBytes(*pub, "mesh", sent.back()).ok());
  }
  const Deadline done(std::chrono::seconds(20));
  while (recorder.recorded() < kFrames && !done.Expired()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(2));  // polling interval inside the deadline
  }
  stop = true;
  t.join();
  ASSERT_TRUE(run_status.ok()) << run_status.ToString();
  EXPECT_EQ(recorder.summary().recorded, uint64_t{kFrames});
  EXPECT_EQ(recorder.summary().mesh, uint64_t{kFrames});

  auto reader = RecordingReader::Open(dir);
  ASSERT_TRUE(reader.ok()) << reader.status().ToString();
  ASSERT_EQ(reader->size(), size_t{kFrames});
  EXPECT_EQ(reader->summary().from_index, uint64_t{kFrames});  // closed cleanly: index complete
  for (int i = 0; i < kFrames; ++i) {
    auto rec = reader->Read(i);
    ASSERT_TRUE(rec.ok());
    EXPECT_EQ(rec->topic, "mesh");
    EXPECT_EQ(rec->frame_id, uint64_t(100 + i));
    ASSERT_EQ(rec->payload, sent[i]) << i;
  }
  // The recorded receive times span about the 10 s that were published.
  const double span_s = (reader->entries().back().wall_ns() - reader->entries().front().wall_ns()) * 1e-9;
  EXPECT_GT(span_s, 9.5);
  EXPECT_LT(span_s, 12.0);

  // Fast playback with loop: the subscriber may join mid-pass, so collect from
  // the first occurrence of record 0 a full pass of 250 messages.
  {
    PlayerOptions po;
    po.recording_dir = dir;
    po.mesh_endpoint = "tcp://127.0.0.1:*";
    po.fast = true;
    po.loop = true;
    Player player(po);
    ASSERT_TRUE(player.Open().ok());
    auto sub = transport::Connect(zmq::socket_type::sub, player.endpoint("mesh"));
    ASSERT_TRUE(sub.ok());
    std::atomic<bool> pstop{false};
    std::thread pt([&] { (void)player.Run(pstop); });
    std::vector<std::string> got;
    bool started = false;
    const Deadline d(std::chrono::seconds(30));
    while (got.size() < size_t{kFrames} && !d.Expired()) {
      auto m = transport::Receive(*sub, std::chrono::milliseconds(500));
      if (!m.ok()) continue;
      EXPECT_EQ(m->topic, "mesh");
      if (!started && m->bytes() == sent[0]) started = true;
      if (started) got.emplace_back(m->bytes());
    }
    pstop = true;
    pt.join();
    ASSERT_EQ(got.size(), size_t{kFrames});
    for (int i = 0; i < kFrames; ++i) ASSERT_EQ(got[i], sent[i]) << i;
  }

  // Real-time playback of records [0, 50): takes the recorded span (~2 s).
  {
    PlayerOptions po;
    po.recording_dir = dir;
    po.mesh_endpoint = "tcp://127.0.0.1:*";
    po.first = 0;
    po.last = 50;
    Player player(po);
    ASSERT_TRUE(player.Open().ok());
    std::atomic<bool> pstop{false};
    Stopwatch sw;
    ASSERT_TRUE(player.Run(pstop).ok());
    const double expected_ms = (reader->entries()[49].wall_ns() - reader->entries()[0].wall_ns()) * 1e-6;
    EXPECT_GE(sw.ElapsedMs(), expected_ms - 2);
    EXPECT_LT(sw.ElapsedMs(), expected_ms + 1000);
    EXPECT_EQ(player.summary().published, 50u);
  }
  fs::remove_all(dir);
}

TEST(RecordingPlayback, FrameIdFromWire) {
  proto::v1::TrackFrame tf;
  tf.set_schema_version(1);
  tf.set_frame_id(77);
  EXPECT_EQ(FrameIdOf("track", tf.SerializeAsString()).value_or(0), 77u);
  EXPECT_EQ(FrameIdOf("health.cam1", tf.SerializeAsString()).value_or(1), 0u);
  EXPECT_FALSE(FrameIdOf("mesh", std::string("\x12\xff\xff\xff", 4)).ok());
}

TEST(RecordingPlayback, OptionsValidate) {
  EXPECT_FALSE(RecorderOptions{}.Validate().ok());
  RecorderOptions r;
  r.mesh_endpoint = "tcp://127.0.0.1:1";
  EXPECT_FALSE(r.Validate().ok());  // no out_dir
  r.out_dir = "/tmp/x";
  EXPECT_TRUE(r.Validate().ok());
  EXPECT_FALSE(PlayerOptions{}.Validate().ok());
}

}  // namespace
}  // namespace hullcast::server
