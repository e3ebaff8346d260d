// Worker → sequencer drop notices on loopback sockets: a WorkerDaemon that
// builds nothing from a ViewSet (stale, too few views) tells the
// SequencerDaemon, which then publishes the frames behind it at once instead
// of holding them for the whole wait (recon/sequencer.h "Drop notices"). The
// assembler is a bare ROUTER here, so the test decides which ViewSets the
// worker gets and in which order.
#include <chrono>
#include <optional>
#include <thread>

#include <gtest/gtest.h>

#include "core/clock.h"
#include "core/transport.h"
#include "proto/convert.h"
#include "recon/assembler_dispatch.h"
#include "recon/contours.h"
#include "recon/recon_daemon.h"
#include "tests/unit/recon/recon_test_support.h"

namespace hullcast::recon {
namespace {

using namespace std::chrono_literals;

std::string CamId(size_t i) { return "cam" + std::to_string(100 + i).substr(1); }

TEST(SequencerDaemon, WorkerDropNoticesReleaseLaterFramesWithoutTheWait) {
  auto dino = testing::LoadDinoSparse(HULLCAST_SOURCE_DIR);
  ASSERT_TRUE(dino.ok()) << dino.status().ToString();
  std::vector<CameraCalibration> cameras;
  std::vector<v1::SilhouetteFrame> views;
  for (size_t i = 0; i < dino->size(); ++i) {
    const auto& v = (*dino)[i];
    cameras.push_back({CamId(i), v.camera});
    auto f = testing::SilhouetteFrameOf(CamId(i), static_cast<uint32_t>(i), v.camera, v.mask);
    ASSERT_TRUE(f.ok()) << f.status().ToString();
    views.push_back(std::move(f).value());
  }
  // A ViewSet of `count` views (fewer than 2: the worker fails it), assembled `age` ago.
  auto set = [&](uint64_t id, size_t count, std::chrono::nanoseconds age) {
    v1::ViewSet s;
    s.set_schema_version(proto::kSchemaVersion);
    s.set_frame_id(id);
    s.set_previous_frame_id(id - 1);
    s.set_assembled_wall_ns(WallNanos() - age.count());
    for (size_t i = 0; i < count; ++i) {
      v1::SilhouetteFrame* v = s.add_views();
      *v = views[i];
      v->set_frame_id(id);
    }
    return s;
  };

  // A long, fixed wait: without the notices the frames behind a dropped one
  // would be held for all of it.
  constexpr auto kWait = 6s;
  SequencerDaemon::Options so;
  so.sequencer.adaptive_wait = false;
  so.sequencer.max_wait_ns = std::chrono::nanoseconds(kWait).count();
  so.pull_endpoint = "tcp://127.0.0.1:*";
  so.pub_endpoint = "tcp://127.0.0.1:*";
  so.loop.poll_ms = 20;
  so.loop.summary_interval_s = 0;
  auto sequencer = SequencerDaemon::Create(so);
  ASSERT_TRUE(sequencer.ok()) << sequencer.status().ToString();

  auto router = transport::Bind(zmq::socket_type::router, "tcp://127.0.0.1:*");
  ASSERT_TRUE(router.ok()) << router.status().ToString();
  WorkerDaemon::Options wo;
  wo.cameras = cameras;
  wo.worker.max_age_ns = std::chrono::nanoseconds(5s).count();
  wo.pull_endpoint = ">" + transport::LastEndpoint(*router);
  wo.push_endpoint = ">" + (*sequencer)->pull_address();
  wo.loop.poll_ms = 20;
  wo.loop.summary_interval_s = 0;
  auto worker = WorkerDaemon::Create(wo);
  ASSERT_TRUE(worker.ok()) << worker.status().ToString();

  auto sub = transport::Connect(zmq::socket_type::sub, (*sequencer)->pub_address());
  ASSERT_TRUE(sub.ok());
  sub->set(zmq::sockopt::subscribe, "mesh");

  std::atomic<bool> stop{false};
  std::thread seq_thread([&] { EXPECT_TRUE((*sequencer)->Run(stop).ok()); });
  std::thread worker_thread([&] { EXPECT_TRUE((*worker)->Run(stop).ok()); });
  struct Join {
    std::atomic<bool>& stop;
    std::thread &a, &b;
    ~Join() {
      stop = true;
      a.join();
      b.join();
    }
  } join{stop, seq_thread, worker_thread};

  // The worker's routing id from its first report.
  std::string worker_id;
  for (Deadline d(10s); worker_id.empty() && !d.Expired();) {
    auto frames = transport::ReceiveFrames(*router, Deadline(100ms));
    if (frames.ok() && frames->size() == 3 && frames->at(1).to_string_view() == kWorkerReportTopic) {
      worker_id = frames->at(0).to_string();
    }
  }
  ASSERT_FALSE(worker_id.empty()) << "no report from the worker";
  for (Deadline d(10s); (*sequencer)->subscriptions() == 0 && !d.Expired();) std::this_thread::sleep_for(5ms);  // polling interval inside the deadline
  ASSERT_GT((*sequencer)->subscriptions(), 0);

  auto send = [&](const v1::ViewSet& s) {
    auto payload = transport::SerializeToFrame(s);
    ASSERT_TRUE(payload.ok());
    zmq::message_t id(worker_id.data(), worker_id.size());
    zmq::message_t topic("viewset", 7);
    ASSERT_TRUE(router->send(id, zmq::send_flags::sndmore));
    ASSERT_TRUE(router->send(topic, zmq::send_flags::sndmore));
    ASSERT_TRUE(router->send(*payload, zmq::send_flags::none));
  };
  auto receive = [&](std::chrono::milliseconds budget) -> std::optional<v1::MeshFrame> {
    auto m = transport::ReceiveMessage<v1::MeshFrame>(*sub, Deadline(budget));
    if (!m.ok()) return std::nullopt;
    return m->message;
  };

  // The first frame waits the whole wait (start-up: an earlier one may come).
  send(set(1, views.size(), 0s));
  auto first = receive(std::chrono::duration_cast<std::chrono::milliseconds>(kWait) + 20s);
  ASSERT_TRUE(first.has_value());
  EXPECT_EQ(first->frame_id(), 1u);

  // 3 is built before 2, which is stale; 5 before 4, which fails (one view).
  // Each built frame waits for its predecessor until the notice comes.
  Stopwatch sw;
  send(set(3, views.size(), 0s));
  send(set(2, views.size(), 10s));
  send(set(5, views.size(), 0s));
  send(set(4, 1, 0s));
  std::vector<v1::MeshFrame> got;
  while (got.size() < 2) {
    auto m = receive(20s);
    ASSERT_TRUE(m.has_value()) << "after " << got.size() << " frames";
    got.push_back(std::move(*m));
  }
  const double ms = sw.ElapsedMs();
  EXPECT_EQ(got[0].frame_id(), 3u);
  EXPECT_EQ(got[0].previous_frame_id(), 1u);  // clients still see that 2 is missing
  EXPECT_EQ(got[1].frame_id(), 5u);
  EXPECT_EQ(got[1].previous_frame_id(), 3u);
  // Well under the wait even on a loaded 2-core host (EPVH on dino-sparse
  // takes a few ms a frame, a few hundred at worst there).
  const double wait_ms = std::chrono::duration<double, std::milli>(kWait).count();
  EXPECT_LT(ms, 0.5 * wait_ms);

  for (Deadline d(5s); (*sequencer)->Snapshot().worker_dropped < 2 && !d.Expired();) std::this_thread::sleep_for(5ms);  // polling interval inside the deadline
  const SequencerSummary ss = (*sequencer)->Snapshot();
  EXPECT_EQ(ss.worker_dropped, 2u);
  EXPECT_EQ(ss.gaps, 0u);
  EXPECT_EQ(ss.published, 3u);
  EXPECT_EQ(ss.bad, 0u);
  // The worker sends a notice before its snapshot counts the drop: poll.
  auto counted = [&] {
    const WorkerSummary w = (*worker)->Snapshot();
    return w.stale == 1 && w.errors == 1 && w.built == 3;
  };
  for (Deadline d(5s); !counted() && !d.Expired();) std::this_thread::sleep_for(5ms);  // polling interval inside the deadline
  const WorkerSummary ws = (*worker)->Snapshot();
  EXPECT_EQ(ws.stale, 1u);
  EXPECT_EQ(ws.errors, 1u);
  EXPECT_EQ(ws.built, 3u);
}

}  // namespace
}  // namespace hullcast::recon
