// The socket edge of tracking: MeshFrames in over SUB, one TrackFrame per
// MeshFrame out over PUB, on loopback TCP with ephemeral ports.
#include "tracking/track_service.h"

#include <gtest/gtest.h>

#include <set>
#include <thread>

#include "proto/convert.h"
#include "tests/unit/tracking/test_shapes.h"

namespace hullcast::tracking {
namespace {

using testing::Capsule;

v1::MeshFrame MakeFrame(uint64_t id) {
  // Two capsules, the second moving 1.5 cm per frame across its axis.
  const double dz = 0.015 * static_cast<double>(id);
  const std::vector<Capsule> parts = {{Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0.5, 0, 0), 0.08, 0},
                                      {Eigen::Vector3d(0, 0.6, dz), Eigen::Vector3d(0.5, 0.6, dz), 0.08, 1}};
  const TriangleMesh mesh = testing::MeshCapsuleUnion(parts, 0.03);
  v1::MeshFrame f;
  proto::MeshToProto(mesh, &f);
  f.set_schema_version(proto::kSchemaVersion);
  f.set_frame_id(id);
  f.mutable_times()->set_trigger_wall_ns(1000 + static_cast<int64_t>(id));
  f.mutable_times()->set_published_wall_ns(2000 + static_cast<int64_t>(id));
  return f;
}

// Waits for the TrackFrame of `frame_id`, skipping older ones.
Result<v1::TrackFrame> WaitFor(zmq::socket_t& sub, uint64_t frame_id, const Deadline& deadline) {
  while (true) {
    HC_ASSIGN_OR_RETURN(auto r, transport::ReceiveMessage<v1::TrackFrame>(sub, deadline));
    if (r.topic != "track") return InternalError("unexpected topic " + r.topic);
    if (r.message.frame_id() == frame_id) return r.message;
  }
}

TEST(TrackService, PublishesOneTrackFramePerMeshFrame) {
  auto mesh_pub = transport::Bind(zmq::socket_type::pub, "tcp://127.0.0.1:*");
  ASSERT_TRUE(mesh_pub.ok()) << mesh_pub.status().ToString();
  TrackServiceOptions options;
  options.mesh_endpoint = ">" + transport::LastEndpoint(*mesh_pub);
  options.track_endpoint = "@tcp://127.0.0.1:*";
  options.tracker.segmentation.target_vertices = 800;
  options.poll = std::chrono::milliseconds(20);
  auto service = TrackService::Create(options);
  ASSERT_TRUE(service.ok()) << service.status().ToString();
  transport::SocketOptions sub_options;
  sub_options.subscriptions = {"track"};
  auto track_sub = transport::Connect(zmq::socket_type::sub, (*service)->track_address(), sub_options);
  ASSERT_TRUE(track_sub.ok()) << track_sub.status().ToString();

  std::atomic<bool> stop{false};
  Status run_status;
  std::thread thread([&] { run_status = (*service)->Run(stop); });

  // PUB/SUB connect asynchronously: repeat frame 0 until its TrackFrame arrives.
  const v1::MeshFrame frame0 = MakeFrame(0);
  bool joined = false;
  for (Deadline join(std::chrono::seconds(20)); !join.Expired() && !joined;) {
    ASSERT_TRUE(transport::Send(*mesh_pub, "mesh", frame0).ok());
    joined = WaitFor(*track_sub, 0, Deadline(std::chrono::milliseconds(200))).ok();
  }
  ASSERT_TRUE(joined) << "no TrackFrame for frame 0";

  // Garbage on the mesh topic is counted, not fatal.
  ASSERT_TRUE(transport::SendBytes(*mesh_pub, "mesh", "\xff\xff not a protobuf").ok());

  constexpr uint64_t kFrames = 6;
  std::set<uint32_t> first_ids;
  for (uint64_t k = 1; k <= kFrames; ++k) {
    const v1::MeshFrame f = MakeFrame(k);
    ASSERT_TRUE(transport::Send(*mesh_pub, "mesh", f).ok());
    auto t = WaitFor(*track_sub, k, Deadline(std::chrono::seconds(20)));
    ASSERT_TRUE(t.ok()) << "frame " << k << ": " << t.status().ToString();
    EXPECT_TRUE(proto::Validate(*t).ok()) << proto::Validate(*t).ToString();
    EXPECT_EQ(t->mesh_times().trigger_wall_ns(), f.times().trigger_wall_ns());
    EXPECT_EQ(t->mesh_times().published_wall_ns(), f.times().published_wall_ns());
    EXPECT_EQ(t->vertex_count(), static_cast<uint32_t>(f.vertices_size() / 3));
    EXPECT_EQ(t->vertex_segments_size(), static_cast<int>(t->vertex_count()));
    EXPECT_GT(t->tracked_wall_ns(), 0);
    std::set<uint32_t> ids;
    size_t assigned = 0;
    for (const auto& s : t->segments()) {
      ids.insert(s.id());
      assigned += s.vertex_count();
      EXPECT_EQ(s.seed_frame_id(), 0u);
    }
    EXPECT_GE(ids.size(), 2u);
    EXPECT_GT(assigned, t->vertex_count() * 9 / 10);
    // A few tracked points per segment (track id = segment id << 32 | point
    // id) and each segment's centroid trajectory over the window (the
    // overlaps are checked by Validate; the two capsules are apart, so none).
    EXPECT_GT(t->points().track_ids_size(), 0);
    for (const uint64_t id : t->points().track_ids()) EXPECT_TRUE(ids.count(static_cast<uint32_t>(id >> 32)));
    EXPECT_EQ(t->trajectories_size(), t->segments_size());
    for (const auto& tr : t->trajectories()) {
      EXPECT_EQ(static_cast<uint32_t>(tr.track_id() & 0xFFFFFFFFu), kCentroidPoint);
      EXPECT_EQ(tr.positions_size(), 3 * static_cast<int>(std::min<uint64_t>(k + 1, 10)));
      EXPECT_EQ(tr.start_frame_id() + tr.positions_size() / 3 - 1, k);
    }
    if (k == 1) first_ids = ids;
    EXPECT_EQ(ids, first_ids) << "frame " << k;
  }
  stop = true;
  thread.join();
  EXPECT_TRUE(run_status.ok()) << run_status.ToString();
  const TrackServiceCounters& c = (*service)->counters();
  EXPECT_GE(c.published, kFrames + 1);
  // The garbage was either parsed and rejected, or superseded by frame 1 before
  // the tracker got to it: never tracked.
  EXPECT_GE(c.bad_messages + c.dropped, 1u);
  EXPECT_EQ(c.publish_errors, 0u);
}

TEST(TrackService, OptionsFromConfig) {
  auto config = ParseStudioConfig(
      "endpoints:\n  mesh_pub: tcp://127.0.0.1:9120\n  track_pub: tcp://127.0.0.1:9130\n"
      "tracking:\n  epsilon: 0.05\n  retire_after_frames: 3\n",
      "test.yaml");
  ASSERT_TRUE(config.ok()) << config.status().ToString();
  auto o = TrackServiceOptions::FromConfig(*config);
  ASSERT_TRUE(o.ok()) << o.status().ToString();
  EXPECT_EQ(o->mesh_endpoint, "tcp://127.0.0.1:9120");
  EXPECT_EQ(o->track_endpoint, "tcp://127.0.0.1:9130");
  EXPECT_DOUBLE_EQ(o->tracker.epsilon, 0.05);
  EXPECT_EQ(o->tracker.retire_after_frames, 3);

  auto bad = ParseStudioConfig("tracking:\n  retire_after_frames: 0\n", "bad.yaml");
  ASSERT_TRUE(bad.ok()) << bad.status().ToString();
  EXPECT_FALSE(TrackServiceOptions::FromConfig(*bad).ok());
}

}  // namespace
}  // namespace hullcast::tracking
