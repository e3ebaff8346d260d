// Issue 4, acceptance 4: 8 simulated views (two actors, the "handshake"
// motion) through assembler → 2 workers → sequencer on loopback. Every frame
// arrives in order, closed and manifold as EPVH reports; with one view
// withheld, frames are built from the other seven and flagged partial; with
// too few views, frames are dropped (counted) and the sequencer skips them.
// Bad messages on the capture stream are counted and change nothing else.
//
// Sockets bind tcp://127.0.0.1:* only; every wait polls with a deadline.
#include <atomic>
#include <iostream>
#include <map>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/clock.h"
#include "core/mesh.h"
#include "core/transport.h"
#include "proto/convert.h"
#include "recon/contours.h"
#include "recon/recon_daemon.h"
#include "simulator/studio.h"

namespace hullcast::recon {
namespace {

using namespace std::chrono_literals;

constexpr int kFrames = 50;
constexpr int kWithheldFrom = 30;   // frames 30..39: cam03 withheld → partial
constexpr int kWithheldTo = 40;
const std::set<int> kStarved = {44, 45};  // only 4 views → below min_cameras 6 → dropped
constexpr const char* kWithheld = "cam03";

struct Scene {
  std::vector<std::string> ids;
  std::vector<CameraCalibration> cameras;
  std::vector<std::vector<v1::SilhouetteFrame>> frames;  // [frame][camera]
};

// Renders the masks and extracts contours once for all tests.
const Scene& GetScene() {
  static Scene* scene = [] {
    auto* s = new Scene();
    sim::SimOptions o;
    o.motion = "handshake";
    o.seed = 1;
    o.num_cameras = 8;
    auto studio = sim::Studio::Create(o);
    if (!studio.ok()) {
      ADD_FAILURE() << studio.status().ToString();
      return s;
    }
    s->ids = (*studio)->camera_ids();
    for (int c = 0; c < (*studio)->num_cameras(); ++c) s->cameras.push_back({s->ids[c], (*studio)->cameras()[c]});
    for (int f = 0; f < kFrames; ++f) {
      std::vector<v1::SilhouetteFrame> views;
      for (int c = 0; c < (*studio)->num_cameras(); ++c) {
        cv::Mat mask;
        Status st = (*studio)->RenderMask(f, c, &mask);
        if (!st.ok()) {
          ADD_FAILURE() << st.ToString();
          return s;
        }
        auto contours = ExtractContours(mask);
        if (!contours.ok()) {
          ADD_FAILURE() << contours.status().ToString();
          return s;
        }
        v1::SilhouetteFrame v;
        v.set_schema_version(proto::kSchemaVersion);
        v.set_camera_id(s->ids[c]);
        v.set_camera_index(static_cast<uint32_t>(c));
        v.set_frame_id(static_cast<uint64_t>(f));
        v.set_width(static_cast<uint32_t>(mask.cols));
        v.set_height(static_cast<uint32_t>(mask.rows));
        proto::SilhouetteToProto(contours->silhouette, &v);
        views.push_back(std::move(v));
      }
      s->frames.push_back(std::move(views));
    }
    return s;
  }();
  return *scene;
}

struct Pipeline {
  std::unique_ptr<SequencerDaemon> sequencer;
  std::unique_ptr<AssemblerDaemon> assembler;
  std::vector<std::unique_ptr<WorkerDaemon>> workers;
  std::atomic<bool> stop{false};
  std::vector<std::thread> threads;
  std::atomic<int> failures{0};

  ~Pipeline() { Stop(); }
  void Start() {
    auto run = [this](auto* d) {
      threads.emplace_back([this, d] {
        if (!d->Run(stop).ok()) ++failures;
      });
    };
    run(sequencer.get());
    for (auto& w : workers) run(w.get());
    run(assembler.get());
  }
  void Stop() {
    stop = true;
    for (auto& t : threads) t.join();
    threads.clear();
  }
};

template <typename F>
bool PollUntil(F condition, std::chrono::milliseconds budget) {
  Deadline d(budget);
  while (!condition()) {
    if (d.Expired()) return false;
    std::this_thread::yield();
    std::this_thread::sleep_for(1ms);  // polling interval, not a fixed wait: the condition decides
  }
  return true;
}

TEST(ReconLive, EightViewsTwoWorkersInOrderWithPartialAndDroppedFrames) {
  const Scene& scene = GetScene();
  ASSERT_EQ(scene.frames.size(), static_cast<size_t>(kFrames));
  ASSERT_EQ(scene.ids.size(), 8u);

  Pipeline p;
  const LoopOptions loop{20, 0};
  SequencerOptions seq;
  // Generous waits: two shared cores can stall a worker for a while, and a
  // frame is only late if its successor has been published before it.
  seq.max_wait_ns = 1500'000'000;
  seq.reorder_window = 8;
  auto sequencer = SequencerDaemon::Create({seq, "tcp://127.0.0.1:*", "tcp://127.0.0.1:*", {}, loop});
  ASSERT_TRUE(sequencer.ok()) << sequencer.status().ToString();
  p.sequencer = std::move(sequencer).value();

  // The capture side binds (as the capture daemon does); an XPUB, so the
  // test sees the assembler's subscription before it publishes (PUB/SUB
  // drops messages sent before that).
  auto pub = transport::Bind(zmq::socket_type::xpub, "tcp://127.0.0.1:*");
  ASSERT_TRUE(pub.ok()) << pub.status().ToString();

  AssemblerDaemon::Options a;
  a.assembler.expected_camera_ids = scene.ids;
  a.assembler.min_cameras = 6;
  a.assembler.deadline_ns = 200'000'000;
  a.capture_endpoint = ">" + transport::LastEndpoint(*pub);
  a.push_endpoint = "tcp://127.0.0.1:*";
  a.loop = loop;
  auto assembler = AssemblerDaemon::Create(a);
  ASSERT_TRUE(assembler.ok()) << assembler.status().ToString();
  p.assembler = std::move(assembler).value();

  for (int i = 0; i < 2; ++i) {
    WorkerDaemon::Options w;
    w.cameras = scene.cameras;
    w.pull_endpoint = ">" + p.assembler->push_address();
    w.push_endpoint = ">" + p.sequencer->pull_address();
    w.queue = 8;  // capacity: more than the frames the test keeps in flight
    w.loop = loop;
    w.name = "worker" + std::to_string(i);
    auto worker = WorkerDaemon::Create(w);
    ASSERT_TRUE(worker.ok()) << worker.status().ToString();
    p.workers.push_back(std::move(worker).value());
  }
  p.Start();

  // The mesh subscriber, connected before anything is published.
  auto sub = transport::Connect(zmq::socket_type::sub, p.sequencer->pub_address(),
                                transport::SocketOptions{.subscriptions = {"mesh"}});
  ASSERT_TRUE(sub.ok()) << sub.status().ToString();
  ASSERT_TRUE(PollUntil([&] { return p.sequencer->subscriptions() >= 1; }, 10s)) << "subscription never arrived";

  {
    auto sub_msg = transport::ReceiveFrames(*pub, Deadline(10s));
    ASSERT_TRUE(sub_msg.ok()) << sub_msg.status().ToString();
  }

  std::vector<v1::MeshFrame> got;
  auto receive_one = [&](std::chrono::milliseconds budget) -> bool {
    auto r = transport::ReceiveMessage<v1::MeshFrame>(*sub, budget);
    if (!r.ok()) return false;
    EXPECT_EQ(r->topic, "mesh");
    got.push_back(std::move(r->message));
    return true;
  };

  // Bad input on the capture stream first: counted, nothing else happens.
  ASSERT_TRUE(transport::SendBytes(*pub, "cam00", std::string("\x0a\xff\xff\xff\xff\x0f", 6)).ok());
  {
    v1::SilhouetteFrame stranger = scene.frames[0][0];
    stranger.set_camera_id("cam99");
    ASSERT_TRUE(transport::Send(*pub, "cam99", stranger).ok());
  }
  ASSERT_TRUE(PollUntil([&] { return p.assembler->Snapshot().bad() >= 2; }, 10s));

  // Publish with a bounded number of frames in flight (4 < the reorder
  // window and the worker queues), so no live queue drops a frame on a slow
  // machine while two workers still finish frames out of order.
  size_t expected_deliveries = 0;
  std::set<uint64_t> expected_ids;
  const Deadline overall(100s);
  for (int f = 0; f < kFrames; ++f) {
    while (got.size() + 4 <= expected_deliveries && !overall.Expired()) receive_one(200ms);
    ASSERT_FALSE(overall.Expired());
    const bool starved = kStarved.count(f) > 0;
    int sent = 0;
    for (int c = 0; c < 8; ++c) {
      const std::string& id = scene.ids[c];
      if (f >= kWithheldFrom && f < kWithheldTo && id == kWithheld) continue;
      if (starved && c >= 4) continue;
      v1::SilhouetteFrame v = scene.frames[f][c];
      v.set_receive_wall_ns(WallNanos());
      v.set_publish_wall_ns(WallNanos());
      ASSERT_TRUE(transport::Send(*pub, id, v).ok());
      ++sent;
    }
    if (f == 20) {  // a duplicate view of a frame already complete is late, nothing else
      ASSERT_TRUE(transport::Send(*pub, scene.ids[0], scene.frames[f][0]).ok());
    }
    if (!starved) {
      ++expected_deliveries;
      expected_ids.insert(static_cast<uint64_t>(f));
    }
  }
  while (got.size() < expected_deliveries && !overall.Expired()) receive_one(200ms);
  // Nothing more may come (e.g. a starved frame built anyway).
  EXPECT_FALSE(receive_one(300ms));

  ASSERT_EQ(got.size(), expected_deliveries);
  std::vector<uint64_t> ids;
  for (const auto& m : got) ids.push_back(m.frame_id());
  EXPECT_TRUE(std::is_sorted(ids.begin(), ids.end()));
  EXPECT_EQ(std::set<uint64_t>(ids.begin(), ids.end()), expected_ids);

  int partial = 0;
  std::vector<uint64_t> not_closed;
  for (const auto& m : got) {
    SCOPED_TRACE("frame " + std::to_string(m.frame_id()));
    ASSERT_TRUE(proto::Validate(m).ok());
    const bool withheld = m.frame_id() >= kWithheldFrom && m.frame_id() < kWithheldTo;
    EXPECT_EQ(m.stats().partial(), withheld);
    EXPECT_EQ(m.stats().camera_count(), withheld ? 7u : 8u);
    std::set<std::string> cams(m.camera_ids().begin(), m.camera_ids().end());
    EXPECT_EQ(cams.count(kWithheld), withheld ? 0u : 1u);
    partial += m.stats().partial();
    // The flags are what the geometry is, and EPVH reports closed + manifold.
    auto mesh = proto::MeshFromProto(m);
    ASSERT_TRUE(mesh.ok()) << mesh.status().ToString();
    const TopologyReport topo = AnalyzeTopology(*mesh);
    EXPECT_EQ(topo.closed, m.stats().closed());
    EXPECT_EQ(topo.manifold, m.stats().manifold());
    if (!m.stats().closed() || !m.stats().manifold()) not_closed.push_back(m.frame_id());
    EXPECT_GT(mesh->num_faces(), 100u);
    // Stage times in pipeline order (one host, one wall clock).
    const auto& t = m.times();
    EXPECT_GT(t.trigger_wall_ns(), 0);
    EXPECT_LE(t.trigger_wall_ns(), t.capture_wall_ns());
    EXPECT_LE(t.capture_wall_ns(), t.assembled_wall_ns());
    EXPECT_LE(t.assembled_wall_ns(), t.recon_start_wall_ns());
    EXPECT_LE(t.recon_start_wall_ns(), t.recon_end_wall_ns());
    EXPECT_LE(t.recon_end_wall_ns(), t.published_wall_ns());
  }
  EXPECT_EQ(partial, kWithheldTo - kWithheldFrom);
  // This test is about the pipeline: the closed/manifold flags travel
  // unchanged and match the geometry (checked above). Whether EPVH closes
  // every hull is issue 4 acceptance 2 (tests/unit/recon); here a few
  // non-manifold frames are tolerated, and listed, so a pipeline regression
  // is not hidden behind an EPVH one. (A wrong camera mapping would break
  // nearly every hull, far above this bound.) At the time of writing EPVH
  // reported 3–4 of the 48 frames closed but not manifold.
  EXPECT_LE(not_closed.size(), got.size() / 4) << ::testing::PrintToString(not_closed);
  if (!not_closed.empty()) {
    std::cout << "frames EPVH reported not closed or not manifold: " << ::testing::PrintToString(not_closed) << "\n";
  }

  p.Stop();
  EXPECT_EQ(p.failures.load(), 0);
  const AssemblerSummary as = p.assembler->Snapshot();
  EXPECT_EQ(as.complete, static_cast<uint64_t>(kFrames - (kWithheldTo - kWithheldFrom) - kStarved.size()));
  EXPECT_EQ(as.partial, static_cast<uint64_t>(kWithheldTo - kWithheldFrom));
  EXPECT_EQ(as.missing_views, static_cast<uint64_t>(kWithheldTo - kWithheldFrom));
  EXPECT_EQ(as.dropped, kStarved.size());
  EXPECT_EQ(as.late, 1u);
  EXPECT_EQ(as.corrupt, 1u);
  EXPECT_EQ(as.unknown_camera, 1u);
  EXPECT_EQ(p.assembler->push_dropped(), 0u);
  const SequencerSummary ss = p.sequencer->Snapshot();
  EXPECT_EQ(ss.published, expected_deliveries);
  EXPECT_EQ(ss.late, 0u);
  EXPECT_EQ(ss.gaps, kStarved.size());
  EXPECT_EQ(ss.partial, static_cast<uint64_t>(kWithheldTo - kWithheldFrom));
  uint64_t built = 0, errors = 0;
  for (const auto& w : p.workers) {
    built += w->Snapshot().built;
    errors += w->Snapshot().errors;
  }
  EXPECT_EQ(built, expected_deliveries);
  EXPECT_EQ(ss.not_closed, not_closed.size());
  EXPECT_EQ(errors, 0u);
  EXPECT_EQ(p.assembler->sent(), expected_deliveries);
  // Both workers took part (the assembler gives each ViewSet to the least-loaded worker).
  for (const auto& w : p.workers) EXPECT_GT(w->Snapshot().built, 0u);
}

}  // namespace
}  // namespace hullcast::recon
