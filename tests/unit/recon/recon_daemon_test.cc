// The recon: section of the studio config (ReconOptions::FromConfig), roles
// and CURVE selection of the live daemons; no sockets are opened here.
#include "recon/recon_daemon.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace hullcast::recon {
namespace {

using ::testing::HasSubstr;

StudioConfig WithRecon(const std::string& recon_yaml) {
  std::string yaml = DefaultStudioYaml();
  const auto at = yaml.find("recon: {}");
  EXPECT_NE(at, std::string::npos);
  yaml.replace(at, 9, recon_yaml);
  auto c = ParseStudioConfig(yaml, "studio.yaml");
  EXPECT_TRUE(c.ok()) << c.status().ToString();
  return c.ok() ? *c : DefaultStudioConfig();
}

TEST(ReconOptions, DefaultsFromTheEmbeddedRoom) {
  auto o = ReconOptions::FromConfig(DefaultStudioConfig());
  ASSERT_TRUE(o.ok()) << o.status().ToString();
  EXPECT_EQ(o->workers, 2);
  EXPECT_EQ(o->assembler.expected_camera_ids.size(), 8u);
  EXPECT_EQ(o->assembler.expected_camera_ids[0], "cam00");
  // 1.5 frame periods at 25 Hz.
  EXPECT_EQ(o->assembler.deadline_ns, 60'000'000);
  // ... as the cap of the adaptive deadline over the last 4 s of frames.
  EXPECT_EQ(o->assembler.adaptive_window, 100u);
  // Latency policy (issue 6 item 7): a camera's view behind its later view is
  // not waited for (absent cameras only on request), ViewSets older than 25
  // frame periods are stale, and the sequencer's
  // wait runs from assembly with a small slack (frames leave the assembler in
  // id order).
  EXPECT_EQ(o->assembler.absent_after_frames, 0u);
  EXPECT_TRUE(o->assembler.camera_streams_in_order);
  EXPECT_EQ(o->worker.max_age_ns, 1'000'000'000);
  EXPECT_EQ(o->sequencer.wait_slack_ns, 5'000'000);
  // Workers ask for one ViewSet at a time (least-loaded dispatch).
  EXPECT_EQ(o->worker_queue, 1u);
  EXPECT_EQ(o->push_queue, 4u);
  EXPECT_TRUE(o->Validate().ok());
}

TEST(ReconOptions, SectionKeysAreRead) {
  auto o = ReconOptions::FromConfig(WithRecon(
      "recon:\n  workers: 3\n  min_cameras: 6\n  deadline_ms: 45.5\n  max_frames_in_flight: 5\n"
      "  reorder_window: 4\n  max_wait_ms: 80\n  worker_queue: 3\n  push_hwm: 1\n  push_queue: 2\n  calibration: cal.yaml\n"
      "  summary_interval_s: 0\n  epvh_parallel: false\n  absent_after_frames: 4\n  max_age_ms: 0\n"
      "  adaptive_deadline: false\n"));
  ASSERT_TRUE(o.ok()) << o.status().ToString();
  EXPECT_EQ(o->workers, 3);
  EXPECT_EQ(o->assembler.min_cameras, 6u);
  EXPECT_EQ(o->assembler.deadline_ns, 45'500'000);
  EXPECT_EQ(o->assembler.adaptive_window, 0u);
  EXPECT_EQ(o->assembler.max_frames_in_flight, 5u);
  EXPECT_EQ(o->sequencer.reorder_window, 4u);
  EXPECT_EQ(o->sequencer.max_wait_ns, 80'000'000);
  EXPECT_EQ(o->worker_queue, 3u);
  EXPECT_EQ(o->push_hwm, 1);
  EXPECT_EQ(o->push_queue, 2u);
  EXPECT_EQ(o->calibration, "cal.yaml");
  EXPECT_EQ(o->summary_interval_s, 0.0);
  EXPECT_FALSE(o->worker.epvh.parallel);
  EXPECT_FALSE(o->worker.colour_options.parallel);
  EXPECT_EQ(o->assembler.absent_after_frames, 4u);
  EXPECT_EQ(o->worker.max_age_ns, 0);
  EXPECT_FALSE(ReconOptions::FromConfig(WithRecon("recon:\n  max_age_ms: -1\n")).ok());
  EXPECT_FALSE(ReconOptions::FromConfig(WithRecon("recon:\n  absent_after_frames: -1\n")).ok());
  EXPECT_FALSE(ReconOptions::FromConfig(WithRecon("recon:\n  push_queue: 0\n")).ok());
}

// The live worker's keys live in the same recon: section.
TEST(ReconOptions, WorkerKeysAreRead) {
  auto o = ReconOptions::FromConfig(WithRecon(
      "recon:\n  colour: false\n  encoding: draco\n  draco_position_bits: 12\n  draco_speed: 5\n"));
  ASSERT_TRUE(o.ok()) << o.status().ToString();
  EXPECT_FALSE(o->worker.colour);
  EXPECT_EQ(o->worker.encoding, v1::GEOMETRY_ENCODING_DRACO);
  auto defaults = ReconOptions::FromConfig(WithRecon("recon: {}\n"));
  ASSERT_TRUE(defaults.ok());
  EXPECT_TRUE(defaults->worker.colour);
  EXPECT_EQ(defaults->worker.encoding, v1::GEOMETRY_ENCODING_RAW);
  auto bad = ReconOptions::FromConfig(WithRecon("recon:\n  encoding: zip\n"));
  ASSERT_FALSE(bad.ok());
  EXPECT_THAT(bad.status().message(), HasSubstr("encoding"));
}

TEST(ReconOptions, ErrorsNameTheKey) {
  auto unknown = ReconOptions::FromConfig(WithRecon("recon:\n  wrokers: 2\n"));
  ASSERT_FALSE(unknown.ok());
  EXPECT_THAT(unknown.status().message(), HasSubstr("wrokers"));
  EXPECT_THAT(unknown.status().message(), HasSubstr("studio.yaml: recon"));
  auto bad = ReconOptions::FromConfig(WithRecon("recon:\n  deadline_ms: soon\n"));
  ASSERT_FALSE(bad.ok());
  EXPECT_THAT(bad.status().message(), HasSubstr("deadline_ms"));
  auto negative = ReconOptions::FromConfig(WithRecon("recon:\n  reorder_window: -1\n"));
  ASSERT_FALSE(negative.ok());
  EXPECT_THAT(negative.status().message(), HasSubstr("reorder_window"));
  auto too_many = ReconOptions::FromConfig(WithRecon("recon:\n  min_cameras: 9\n"));
  ASSERT_FALSE(too_many.ok());
  EXPECT_THAT(too_many.status().message(), HasSubstr("min_cameras"));
  auto workers = ReconOptions::FromConfig(WithRecon("recon:\n  workers: 0\n"));
  ASSERT_FALSE(workers.ok());
  EXPECT_THAT(workers.status().message(), HasSubstr("workers"));
}

TEST(ReconOptions, CalibrationFileIsRequiredToNameEveryCamera) {
  StudioConfig c = DefaultStudioConfig();
  auto o = ReconOptions::FromConfig(c);
  ASSERT_TRUE(o.ok());
  auto none = LoadReconCalibration(c, *o);
  EXPECT_EQ(none.status().code(), StatusCode::kNotFound);  // nothing named: the caller decides
  o->calibration = "/nonexistent/calibration.yaml";
  EXPECT_FALSE(LoadReconCalibration(c, *o).ok());
}

TEST(ReconRole, Parse) {
  EXPECT_EQ(*ParseReconRole("assembler"), ReconRole::kAssembler);
  EXPECT_EQ(*ParseReconRole("worker"), ReconRole::kWorker);
  EXPECT_EQ(*ParseReconRole("sequencer"), ReconRole::kSequencer);
  EXPECT_EQ(*ParseReconRole("all"), ReconRole::kAll);
  EXPECT_FALSE(ParseReconRole("workers").ok());
}

TEST(CurveFor, ServerBindsClientConnects) {
  SecurityConfig plain;
  auto none = CurveFor(plain, transport::Attach::kBind);
  ASSERT_TRUE(none.ok());
  EXPECT_FALSE(none->has_value());
  auto keys = transport::GenerateCurveKeyPair();
  if (!keys.ok()) GTEST_SKIP() << "libzmq without CURVE";
  SecurityConfig s;
  s.server_public_key = keys->public_key;
  s.server_secret_key = keys->secret_key;
  auto server = CurveFor(s, transport::Attach::kBind);
  ASSERT_TRUE(server.ok() && server->has_value());
  EXPECT_TRUE((*server)->server);
  auto client = CurveFor(s, transport::Attach::kConnect);
  ASSERT_TRUE(client.ok() && client->has_value());
  EXPECT_FALSE((*client)->server);
  EXPECT_EQ((*client)->server_public_key, keys->public_key);
  EXPECT_TRUE((*client)->Validate().ok());  // a fresh client pair when the config has none
  s.server_secret_key.clear();
  EXPECT_FALSE(CurveFor(s, transport::Attach::kBind).ok());
}

}  // namespace
}  // namespace hullcast::recon
