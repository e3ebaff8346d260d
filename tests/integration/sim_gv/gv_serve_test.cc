// The GigE Vision server with the test-card frame source: every pixel format,
// regions, the Line0 sync, and the faults (drops, jitter, outages), received
// through Aravis on loopback. The studio renderer is used in gv_studio_test.cc.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <map>
#include <set>

#include "simulator/gv_server.h"
#include "tests/integration/sim_gv/gv_test_client.h"

namespace hullcast::sim {
namespace {

using testing::GvClient;
using testing::Received;
using namespace std::chrono_literals;

constexpr int kW = 320, kH = 240;

class GvServeTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const Status s = testing::EnsureLoopbackAliases({"127.0.0.60", "127.0.0.61"});
    ASSERT_TRUE(s.ok()) << s.ToString();
  }

  std::unique_ptr<GvServer> Serve(int cameras, ServeOptions options = {}) {
    source_ = std::make_unique<PatternFrameSource>(cameras, kW, kH);
    options.first_address = "127.0.0.60";
    auto server = GvServer::Start(*source_, options);
    EXPECT_TRUE(server.ok()) << server.status().ToString();
    return server.ok() ? std::move(server).value() : nullptr;
  }

  // The scene frame a received buffer shows, decoded from its pixels.
  static Result<PatternCode> Decode(const Received& r) {
    HC_ASSIGN_OR_RETURN(cv::Mat rgb, GvToRgb(r.data.data(), r.data.size(), static_cast<GvPixelFormat>(r.pixel_format),
                                             r.width, r.height));
    return DecodePatternFrame(rgb);
  }

  std::unique_ptr<PatternFrameSource> source_;
};

TEST_F(GvServeTest, EveryPixelFormatShowsTheRecordedSceneFrame) {
  auto server = Serve(1);
  ASSERT_NE(server, nullptr);
  int64_t expected_index = 0;
  for (const auto& name : GvPixelFormatNames()) {
    GvClient::Config cfg;
    cfg.pixel_format = name;
    auto client = GvClient::Open("127.0.0.60", cfg);
    ASSERT_TRUE(client.ok()) << name << ": " << client.status().ToString();
    EXPECT_EQ((*client)->Serial(), "HC-SIM-00");
    EXPECT_EQ(arv_camera_gv_get_packet_size((*client)->camera(), nullptr), 8192u);  // ServeOptions::packet_size
    for (int i = 0; i < 5; ++i) {
      auto r = (*client)->TriggerAndPop(3000);
      ASSERT_TRUE(r.ok()) << name << ": " << r.status().ToString();
      ASSERT_EQ(r->status, ARV_BUFFER_STATUS_SUCCESS) << name;
      EXPECT_EQ(GvPixelFormatName(static_cast<GvPixelFormat>(r->pixel_format)), name);
      EXPECT_EQ(r->width, kW);
      EXPECT_EQ(r->height, kH);
      auto entry = server->record().FindByFrameId(0, r->frame_id);
      ASSERT_TRUE(entry.has_value()) << "frame id " << r->frame_id << " not in the trigger record";
      EXPECT_EQ(entry->source, TriggerSource::kSoftware);
      EXPECT_EQ(entry->trigger_index, expected_index++);  // counted over the whole serve
      EXPECT_EQ(entry->scene_frame, entry->trigger_index);
      EXPECT_EQ(entry->timestamp_ns, r->timestamp_ns);
      auto code = Decode(*r);
      ASSERT_TRUE(code.ok()) << name << ": " << code.status().ToString();
      EXPECT_EQ(code->frame, entry->scene_frame) << name;
      EXPECT_EQ(code->camera, 0);
    }
  }
}

TEST_F(GvServeTest, RegionIsCutFromTheRender) {
  auto server = Serve(1);
  ASSERT_NE(server, nullptr);
  GvClient::Config cfg;
  cfg.width = 160;
  cfg.height = 100;
  auto client = GvClient::Open("127.0.0.60", cfg);
  ASSERT_TRUE(client.ok()) << client.status().ToString();
  auto r = (*client)->TriggerAndPop(3000);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  ASSERT_EQ(r->status, ARV_BUFFER_STATUS_SUCCESS);
  ASSERT_EQ(r->width, 160);
  ASSERT_EQ(r->height, 100);
  auto entry = server->record().FindByFrameId(0, r->frame_id);
  ASSERT_TRUE(entry.has_value());
  cv::Mat full;
  ASSERT_TRUE(source_->RenderRgb(entry->scene_frame, 0, &full).ok());
  cv::Mat got(100, 160, CV_8UC3, r->data.data());
  EXPECT_EQ(cv::norm(got, full(cv::Rect(0, 0, 160, 100)), cv::NORM_INF), 0.0);
}

// sim.serve.prerender_frames: the take rendered before the serve shows the
// same (scene frame, camera) as a live render would, from first_frame on, and
// frames past the take are rendered live.
TEST_F(GvServeTest, PrerenderedTakeShowsTheSameFramesAsLiveRendering) {
  ServeOptions options;
  options.first_frame = 5;
  options.prerender_frames = 3;
  auto server = Serve(2, options);
  ASSERT_NE(server, nullptr);
  auto client = GvClient::Open("127.0.0.61", GvClient::Config{});  // the second camera: the take's camera index
  ASSERT_TRUE(client.ok()) << client.status().ToString();
  for (int i = 0; i < 6; ++i) {  // 3 pre-rendered, 3 rendered live
    auto r = (*client)->TriggerAndPop(3000);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    ASSERT_EQ(r->status, ARV_BUFFER_STATUS_SUCCESS);
    auto entry = server->record().FindByFrameId(1, r->frame_id);
    ASSERT_TRUE(entry.has_value()) << "frame id " << r->frame_id << " not in the trigger record";
    EXPECT_EQ(entry->scene_frame, 5 + i);
    auto code = Decode(*r);
    ASSERT_TRUE(code.ok()) << code.status().ToString();
    EXPECT_EQ(code->frame, entry->scene_frame);
    EXPECT_EQ(code->camera, 1);
  }
  options.prerender_frames = -1;
  EXPECT_THAT(options.Validate().message(), ::testing::HasSubstr("prerender_frames"));
}

// Line0: the studio's sync pulses trigger both cameras; a pulse index is the
// same scene frame on every camera, and both expose within one trigger-grid
// period of each other.
TEST_F(GvServeTest, Line0PulsesTriggerEveryCameraAtTheSameInstant) {
  ServeOptions options;
  options.line0_rate_hz = 20;
  // Aravis' device, as this test was written for: its trigger-poll grid
  // bounds the skew asserted below. (Buffers in status CLEARED seen here on a
  // loaded host on 2026-12-15 came with both devices, from the test client's
  // one-payload socket buffer, since raised: gv_test_client.h.)
  options.device = "aravis";
  auto server = Serve(2, options);
  ASSERT_NE(server, nullptr);
  GvClient::Config cfg;
  cfg.trigger = "Line0";
  cfg.buffers = 32;
  std::vector<std::unique_ptr<GvClient>> clients;
  for (const char* a : {"127.0.0.60", "127.0.0.61"}) {
    auto c = GvClient::Open(a, cfg);
    ASSERT_TRUE(c.ok()) << c.status().ToString();
    clients.push_back(std::move(c).value());
  }
  // Only frames after both receivers are streaming count (opening a camera takes
  // a while, and the fake camera polls every 100 ms until it sent its first
  // frame, so it can answer a pulse late). Alternate between the cameras so
  // neither stream runs out of buffers.
  const int64_t t_ready = WallNanos() + 150'000'000;
  std::map<int64_t, std::vector<TriggerEntry>> by_pulse;
  int counted[2] = {0, 0};
  Deadline deadline(30s);
  while ((counted[0] < 15 || counted[1] < 15) && !deadline.Expired()) {
    for (int cam = 0; cam < 2; ++cam) {
      if (counted[cam] >= 15) continue;
      auto r = clients[cam]->Pop(5000);
      ASSERT_TRUE(r.ok()) << "camera " << cam << ": " << r.status().ToString();
      ASSERT_EQ(r->status, ARV_BUFFER_STATUS_SUCCESS);
      auto e = server->record().FindByFrameId(cam, r->frame_id);
      ASSERT_TRUE(e.has_value());
      EXPECT_EQ(e->source, TriggerSource::kLine0);
      auto code = Decode(*r);
      ASSERT_TRUE(code.ok()) << code.status().ToString();
      EXPECT_EQ(code->frame, e->scene_frame);
      EXPECT_EQ(code->camera, cam);
      if (e->wall_ns < t_ready) continue;
      ++counted[cam];
      by_pulse[e->trigger_index].push_back(*e);
    }
  }
  int shared = 0;
  std::vector<int64_t> skew;
  for (const auto& [pulse, entries] : by_pulse) {
    if (entries.size() != 2) continue;
    ++shared;
    EXPECT_EQ(entries[0].scene_frame, entries[1].scene_frame);
    skew.push_back(std::llabs(entries[0].wall_ns - entries[1].wall_ns));
  }
  EXPECT_GE(shared, 10);  // of 15 per camera (a pulse can find one camera busy)
  // Both devices wake on the same 1/trigger_poll_hz grid (5 ms) after a pulse. A
  // loaded machine can delay one thread now and then, so the median is checked.
  ASSERT_FALSE(skew.empty());
  std::nth_element(skew.begin(), skew.begin() + skew.size() / 2, skew.end());
  EXPECT_LT(skew[skew.size() / 2], 12'000'000) << "median skew between cameras, ns";
  EXPECT_GE(server->line0_pulses(), 12);
  // While they are in Line0 mode the emulation restores the register after each pulse.
  GError* err = nullptr;
  const char* src = arv_camera_get_string(clients[0]->camera(), "TriggerSource", &err);
  // (Either value is possible in the short window of an armed pulse.)
  EXPECT_TRUE(src != nullptr && (std::string(src) == "Line0" || std::string(src) == "Software"));
  g_clear_error(&err);
}

TEST_F(GvServeTest, FreeRunCountsTheCamerasOwnFrames) {
  auto server = Serve(1);
  ASSERT_NE(server, nullptr);
  GvClient::Config cfg;
  cfg.trigger = "Off";
  auto client = GvClient::Open("127.0.0.60", cfg);
  ASSERT_TRUE(client.ok()) << client.status().ToString();
  for (int i = 0; i < 5; ++i) {
    auto r = (*client)->Pop(3000);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    auto e = server->record().FindByFrameId(0, r->frame_id);
    ASSERT_TRUE(e.has_value());
    EXPECT_EQ(e->source, TriggerSource::kFreeRun);
    auto code = Decode(*r);
    ASSERT_TRUE(code.ok());
    EXPECT_EQ(code->frame, e->scene_frame);
  }
}

// Drops and jitter follow the seeded plan: the receiver gets exactly the frames
// the plan keeps, each with the jittered timestamp the record holds.
TEST_F(GvServeTest, DroppedFramesAndJitterFollowThePlan) {
  ServeOptions options;
  options.faults.seed = 5;
  options.faults.drop_rate = 0.3;
  options.faults.timestamp_jitter_us = 500;
  auto server = Serve(1, options);
  ASSERT_NE(server, nullptr);
  auto client = GvClient::Open("127.0.0.60", {});
  ASSERT_TRUE(client.ok()) << client.status().ToString();
  const FaultPlan& plan = server->fault_plan();
  int dropped = 0, received = 0;
  double jitter_sq = 0;
  for (int k = 0; k < 40; ++k) {
    ASSERT_TRUE((*client)->Trigger().ok());
    ASSERT_TRUE(server->record().WaitForCount(0, k + 1, 5s)) << "trigger " << k << " not answered";
    const TriggerEntry e = server->record().Entries(0).back();
    ASSERT_EQ(e.trigger_index, k);
    EXPECT_EQ(e.dropped, plan.DropsFrame(0, k));
    EXPECT_EQ(e.jitter_ns, plan.TimestampJitterNs(0, k));
    jitter_sq += (1e-3 * e.jitter_ns) * (1e-3 * e.jitter_ns);  // µs²
    if (e.dropped) {
      ++dropped;
      continue;
    }
    auto r = (*client)->Pop(3000);
    ASSERT_TRUE(r.ok()) << "trigger " << k << ": " << r.status().ToString();
    ASSERT_EQ(r->status, ARV_BUFFER_STATUS_SUCCESS);
    EXPECT_EQ(r->frame_id, e.frame_id) << "trigger " << k;  // no dropped frame slipped in
    EXPECT_EQ(r->timestamp_ns, e.timestamp_ns);
    auto code = Decode(*r);
    ASSERT_TRUE(code.ok());
    EXPECT_EQ(code->frame, k);
    ++received;
  }
  EXPECT_FALSE((*client)->Pop(200).ok()) << "a dropped frame arrived after all";
  EXPECT_GT(dropped, 3);
  EXPECT_GT(received, 20);
  EXPECT_GT(std::sqrt(jitter_sq / 40), 200.0);  // µs: the jitter is there (sigma 500)
  EXPECT_EQ(server->Report().dropped[0], static_cast<uint64_t>(dropped));
}

// Acceptance 3, link mode: the camera stops answering for T = 2 s (scheduled
// from the fault config) and comes back with its registers; the receiver sees
// timeouts, then frames again on the same session.
TEST_F(GvServeTest, CameraDisappearsAndReturnsLink) {
  ServeOptions options;
  options.faults.outages = {{0, 1.0, 2.0, OutageMode::kLink}};
  const auto t0 = std::chrono::steady_clock::now();
  auto server = Serve(1, options);
  ASSERT_NE(server, nullptr);
  auto client = GvClient::Open("127.0.0.60", {});
  ASSERT_TRUE(client.ok()) << client.status().ToString();
  int before = 0, failures = 0, after = 0;
  Deadline deadline(20s);
  while (!deadline.Expired() && after < 5) {
    if (!server->IsUp(0)) {
      // Away: nothing arrives (a trigger sent now would block in GVCP retries
      // and go through once the camera is back, so just wait for frames).
      auto r = (*client)->Pop(200);
      EXPECT_FALSE(r.ok()) << "a frame while the camera is away";
      ++failures;
      continue;
    }
    auto r = (*client)->TriggerAndPop(1000);
    if (r.ok() && r->status == ARV_BUFFER_STATUS_SUCCESS) {
      auto e = server->record().FindByFrameId(0, r->frame_id);
      ASSERT_TRUE(e.has_value());
      (e->generation == 0 ? before : after)++;
      auto code = Decode(*r);
      ASSERT_TRUE(code.ok());
      EXPECT_EQ(code->frame, e->scene_frame);
    } else {
      ++failures;  // the trigger or its frame was lost in the outage
    }
  }
  EXPECT_GT(before, 0);
  EXPECT_GT(failures, 0);
  EXPECT_GE(after, 5) << "no frames after the camera came back";
  EXPECT_GE(std::chrono::steady_clock::now() - t0, 3000ms);
  EXPECT_EQ(server->Report().outages, 1);
  EXPECT_TRUE(server->IsUp(0));
}

// Power cycle: the device returns with power-on registers, the old session is
// gone (timeouts), and a receiver that reopens it gets frames again; the trigger
// count of the camera goes on where it was.
TEST_F(GvServeTest, CameraPowerCyclesAndTheReceiverReopens) {
  auto server = Serve(1);
  ASSERT_NE(server, nullptr);
  auto client = GvClient::Open("127.0.0.60", {});
  ASSERT_TRUE(client.ok()) << client.status().ToString();
  for (int i = 0; i < 3; ++i) ASSERT_TRUE((*client)->TriggerAndPop(3000).ok());
  ASSERT_TRUE(server->TakeDown(0, OutageMode::kPowerCycle).ok());
  EXPECT_FALSE(server->IsUp(0));
  EXPECT_FALSE((*client)->Pop(300).ok());
  EXPECT_FALSE(server->TakeDown(0, OutageMode::kLink).ok());  // already down
  ASSERT_TRUE(server->BringUp(0).ok());
  // The old session: acquisition stopped by the reboot, so no frame comes.
  (void)(*client)->Trigger();
  EXPECT_FALSE((*client)->Pop(500).ok());
  (*client)->Close();
  Result<std::unique_ptr<GvClient>> again = UnavailableError("not yet");
  Deadline deadline(10s);
  while (!deadline.Expired() && !again.ok()) again = GvClient::Open("127.0.0.60", {});
  ASSERT_TRUE(again.ok()) << again.status().ToString();
  auto r = (*again)->TriggerAndPop(3000);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  auto e = server->record().FindByFrameId(0, r->frame_id);
  ASSERT_TRUE(e.has_value());
  EXPECT_EQ(e->generation, 1);
  EXPECT_EQ(e->trigger_index, 3);
  auto code = Decode(*r);
  ASSERT_TRUE(code.ok());
  EXPECT_EQ(code->frame, 3);
}

TEST_F(GvServeTest, WritesTheStudioConfigAndTriggerLog) {
  ServeOptions options;
  options.config_out = ::testing::TempDir() + "/gv_served_studio.yaml";
  options.trigger_log = ::testing::TempDir() + "/gv_trigger_log.jsonl";
  auto server = Serve(2, options);
  ASSERT_NE(server, nullptr);
  auto config = LoadStudioConfig(options.config_out);
  ASSERT_TRUE(config.ok()) << config.status().ToString();
  ASSERT_EQ(config->cameras.size(), 2u);
  EXPECT_EQ(config->cameras[1].address, "127.0.0.61");
  EXPECT_EQ(config->cameras[1].serial, "HC-SIM-01");
  EXPECT_EQ(config->cameras[1].backend, "aravis");
  // The capture side finds the camera by what the config says.
  auto client = GvClient::Open(config->cameras[1].address, {});
  ASSERT_TRUE(client.ok()) << client.status().ToString();
  EXPECT_EQ((*client)->Serial(), config->cameras[1].serial);
  ASSERT_TRUE((*client)->TriggerAndPop(3000).ok());
  std::ifstream log(options.trigger_log);
  std::string line;
  ASSERT_TRUE(std::getline(log, line));
  EXPECT_THAT(line, ::testing::HasSubstr("\"camera\":1,\"trigger_index\":0,\"source\":\"software\""));
}

TEST_F(GvServeTest, MissingAddressIsReportedClearly) {
  PatternFrameSource source(1, kW, kH);
  ServeOptions options;
  options.first_address = "127.0.0.254";  // not added by deploy/loopback-aliases
  auto server = GvServer::Start(source, options);
  ASSERT_FALSE(server.ok());
  EXPECT_THAT(server.status().message(), ::testing::HasSubstr("deploy/loopback-aliases"));
}

}  // namespace
}  // namespace hullcast::sim
