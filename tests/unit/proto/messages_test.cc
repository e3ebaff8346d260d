#include "proto/messages.h"

#include <functional>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/unit/proto/samples.h"

namespace hullcast::proto {
namespace {

using ::testing::HasSubstr;
using namespace hullcast::proto::testing;

template <typename T>
struct Edit {
  const char* name;
  std::function<void(T&)> edit;
  const char* error;
};

template <typename T>
void ExpectRejected(const T& good, const std::vector<Edit<T>>& edits) {
  ASSERT_TRUE(Validate(good).ok()) << Validate(good).ToString();
  for (const auto& e : edits) {
    T m = good;
    e.edit(m);
    Status s = Validate(m);
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << e.name;
    EXPECT_THAT(s.message(), HasSubstr(e.error)) << e.name << ": " << s.ToString();
    // And through the wire: parsing keeps the violation.
    auto parsed = ParseAndValidate<T>(m.SerializeAsString());
    EXPECT_FALSE(parsed.ok()) << e.name;
  }
}

TEST(ParseMessage, RoundTripAndErrors) {
  const v1::MeshFrame mesh = SampleMeshFrame();
  const std::string bytes = mesh.SerializeAsString();
  auto ok = ParseMessage<v1::MeshFrame>(bytes);
  ASSERT_TRUE(ok.ok()) << ok.status().ToString();
  EXPECT_EQ(ok->SerializeAsString(), bytes);

  // Truncated inside the packed vertex array.
  auto truncated = ParseMessage<v1::MeshFrame>(std::string_view(bytes).substr(0, bytes.size() / 2));
  ASSERT_FALSE(truncated.ok());
  EXPECT_EQ(truncated.status().code(), StatusCode::kDataLoss);
  EXPECT_THAT(truncated.status().message(), HasSubstr("hullcast.v1.MeshFrame"));

  // Garbage: an invalid wire type (7) in the first tag.
  auto garbage = ParseMessage<v1::MeshFrame>(std::string("\x0f\x01\x02", 3));
  EXPECT_EQ(garbage.status().code(), StatusCode::kDataLoss);

  // A string field with invalid UTF-8 is a parse error, not a crash.
  std::string bad_utf8 = "\x12\x02\xff\xfe";  // field 2 (camera_id), 2 bytes
  auto utf = ParseMessage<v1::SilhouetteFrame>(bad_utf8);
  EXPECT_EQ(utf.status().code(), StatusCode::kDataLoss);

  // Empty bytes parse as an empty message, whose schema_version 0 is refused.
  auto empty = ParseMessage<v1::Health>("");
  ASSERT_FALSE(empty.ok());
  EXPECT_THAT(empty.status().message(), HasSubstr("schema_version 0, expected 1"));

  // Non-root messages have no version check.
  v1::Ring ring;
  ring.add_xy(1);
  EXPECT_TRUE(ParseMessage<v1::Ring>(ring.SerializeAsString()).ok());
}

TEST(ParseMessage, EveryRootSampleValidates) {
  EXPECT_TRUE(ParseAndValidate<v1::CameraInfo>(SampleCameraInfo().SerializeAsString()).ok());
  EXPECT_TRUE(ParseAndValidate<v1::Calibration>(SampleCalibration().SerializeAsString()).ok());
  EXPECT_TRUE(ParseAndValidate<v1::SilhouetteFrame>(SampleSilhouetteFrame().SerializeAsString()).ok());
  EXPECT_TRUE(ParseAndValidate<v1::ViewSet>(SampleViewSet().SerializeAsString()).ok());
  EXPECT_TRUE(ParseAndValidate<v1::MeshFrame>(SampleMeshFrame().SerializeAsString()).ok());
  EXPECT_TRUE(ParseAndValidate<v1::TrackFrame>(SampleTrackFrame().SerializeAsString()).ok());
  EXPECT_TRUE(ParseAndValidate<v1::Health>(SampleHealth().SerializeAsString()).ok());
  EXPECT_TRUE(ParseAndValidate<v1::ControlRequest>(SampleControlRequest().SerializeAsString()).ok());
  EXPECT_TRUE(ParseAndValidate<v1::ControlReply>(SampleControlReply().SerializeAsString()).ok());
  EXPECT_TRUE(ParseAndValidate<v1::RecordingIndex>(SampleRecordingIndex().SerializeAsString()).ok());
}

TEST(Validate, ViewSet) {
  ExpectRejected<v1::ViewSet>(SampleViewSet(), {
      {"frame mismatch", [](auto& m) { m.mutable_views(1)->set_frame_id(43); }, "has frame_id 43"},
      {"duplicate view", [](auto& m) { m.mutable_views(1)->set_camera_id("cam0"); }, "two views of camera 'cam0'"},
      {"unexpected", [](auto& m) { m.mutable_views(1)->set_camera_id("cam9"); }, "unexpected camera 'cam9'"},
      {"missing and present", [](auto& m) { m.add_missing_camera_ids("cam1"); }, "both present and missing"},
      {"partial flag", [](auto& m) { m.set_partial(false); }, "partial not set"},
      {"bad view", [](auto& m) { m.mutable_views(0)->mutable_polygons(0)->mutable_outer()->clear_xy(); }, "views[0]"},
      {"schema", [](auto& m) { m.mutable_views(0)->set_schema_version(2); }, "schema_version 2"},
  });
}

TEST(Validate, TrackFrame) {
  ExpectRejected<v1::TrackFrame>(SampleTrackFrame(), {
      {"segment count", [](auto& m) { m.add_vertex_segments(3); }, "9 vertex_segments for 8"},
      {"unknown segment", [](auto& m) { m.set_vertex_segments(0, 4); }, "unknown segment 4"},
      {"duplicate id", [](auto& m) { m.mutable_segments(1)->set_id(3); }, "duplicate id 3"},
      {"reserved id", [](auto& m) { m.mutable_segments(1)->set_id(kNoSegment); }, "reserved"},
      {"reliability", [](auto& m) { m.mutable_segments(0)->set_reliability(1.5f); }, "reliability"},
      {"rigid", [](auto& m) { m.mutable_segments(0)->mutable_frame_from_seed()->clear_translation(); }, "translation has 0"},
      {"seed in future", [](auto& m) { m.mutable_segments(0)->set_seed_frame_id(99); }, "seed frame after"},
      {"overlap lengths", [](auto& m) { m.mutable_overlaps()->add_weights(0.1f); }, "differ in length"},
      {"overlap vertex", [](auto& m) { m.mutable_overlaps()->set_vertex_ids(0, 8); }, "overlaps vertex 8"},
      {"points lengths", [](auto& m) { m.mutable_points()->add_positions(0); }, "points arrays"},
      {"points vertex", [](auto& m) { m.mutable_points()->set_vertex_ids(0, 8); }, "points vertex 8"},
      {"trajectory", [](auto& m) { m.mutable_trajectories(0)->add_positions(1); }, "xyz triples"},
  });
}

TEST(Validate, HealthControlRecording) {
  ExpectRejected<v1::Health>(SampleHealth(), {
      {"camera id", [](auto& m) { m.mutable_cameras(0)->clear_id(); }, "empty id"},
      {"fps", [](auto& m) { m.mutable_cameras(0)->set_fps(-1); }, "fps"},
      {"stage name", [](auto& m) { m.mutable_stages(0)->clear_stage(); }, "empty name"},
  });
  ExpectRejected<v1::ControlRequest>(SampleControlRequest(), {
      {"no command", [](auto& m) { m.clear_command(); }, "no command"},
      {"exposure", [](auto& m) { m.mutable_set_exposure()->set_exposure_us(0); }, "positive"},
      {"exposure camera", [](auto& m) { m.mutable_set_exposure()->clear_camera_id(); }, "without camera id"},
      {"gain camera", [](auto& m) { m.mutable_set_gain()->set_gain_db(3); }, "without camera id"},
      {"gain", [](auto& m) {
         m.mutable_set_gain()->set_camera_id("cam0");
         m.mutable_set_gain()->set_gain_db(std::nan(""));
       }, "not finite"},
      {"record path", [](auto& m) { m.mutable_start_recording(); }, "without path"},
      {"learn ids", [](auto& m) { m.mutable_learn_background()->add_camera_ids(""); }, "empty camera id"},
  });
  ExpectRejected<v1::ControlReply>(SampleControlReply(), {
      {"ok vs code", [](auto& m) { m.set_status_code(3); }, "ok disagrees"},
      {"no message", [](auto& m) { m.set_ok(false); m.set_status_code(1); }, "without an error message"},
      {"unknown code", [](auto& m) { m.set_status_code(99); }, "unknown status_code"},
      {"camera", [](auto& m) { m.mutable_cameras()->mutable_cameras(0)->clear_k(); }, "k has 0"},
  });
  ExpectRejected<v1::RecordingIndex>(SampleRecordingIndex(), {
      {"topic", [](auto& m) { m.mutable_entries(0)->clear_topic(); }, "empty topic"},
      {"absolute", [](auto& m) { m.mutable_entries(1)->set_chunk_file("/etc/passwd"); }, "not a relative path"},
      {"dotdot", [](auto& m) { m.mutable_entries(1)->set_chunk_file("chunks/../../x"); }, "not a relative path"},
      {"overflow", [](auto& m) { m.mutable_entries(2)->set_offset(UINT64_MAX); }, "overflows"},
  });
  v1::RecordingIndex dots = SampleRecordingIndex();
  dots.mutable_entries(0)->set_chunk_file("chunks/..hidden/x..bin");  // ".." only as a whole component
  EXPECT_TRUE(Validate(dots).ok()) << Validate(dots).ToString();
}

}  // namespace
}  // namespace hullcast::proto
