// Acceptance 4 of issue 2: random, truncated and mutated buffers decoded as
// every message type give a Status error or a message that then fails or
// passes semantic validation; never a crash. Whatever passes validation must
// also decode into core types whose invariants hold (the validator is the
// only guard a stage has).
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "proto/convert.h"
#include "proto/draco_codec.h"
#include "tests/unit/proto/samples.h"

namespace hullcast::proto {
namespace {

using namespace hullcast::proto::testing;

struct Outcomes {
  int attempts = 0;
  int parse_errors = 0;
  int invalid = 0;
  int valid = 0;
};

// Post-validation invariants per type: a message that passes Validate must be
// usable as-is by the stage that consumes it.
void CheckUsable(const v1::CameraInfo& m) {
  auto cam = CameraFromInfo(m);
  ASSERT_TRUE(cam.ok()) << cam.status().ToString();
  EXPECT_GT(cam->K(0, 0), 0);
  EXPECT_GT(cam->width, 0);
}
void CheckUsable(const v1::Calibration& m) {
  auto cams = CamerasFromCalibration(m);
  ASSERT_TRUE(cams.ok()) << cams.status().ToString();
  EXPECT_EQ(cams->size(), static_cast<size_t>(m.cameras_size()));
}
void CheckUsable(const v1::SilhouetteFrame& m) {
  auto s = SilhouetteFromProto(m);
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  for (const auto& p : *s) {
    EXPECT_GE(p.outer.size(), 3u);
    EXPECT_GT(SignedArea(p.outer), 0);
    for (const auto& h : p.holes) EXPECT_GE(h.size(), 3u);
  }
}
void CheckUsable(const v1::ViewSet& m) {
  for (const auto& v : m.views()) CheckUsable(v);
}
void CheckUsable(const v1::MeshFrame& m) {
  auto mesh = MeshFromProto(m);
  if (m.encoding() == v1::GEOMETRY_ENCODING_DRACO && !mesh.ok()) {
    // Validation cannot see inside a Draco payload; decoding reports it.
    EXPECT_EQ(mesh.status().code(), StatusCode::kDataLoss) << mesh.status().ToString();
    return;
  }
  ASSERT_TRUE(mesh.ok()) << mesh.status().ToString();
  for (const auto& f : mesh->faces) {
    for (VertexId v : f) ASSERT_LT(v.value, mesh->num_vertices());
  }
  EXPECT_TRUE(mesh->colors.empty() || mesh->colors.size() == mesh->num_vertices());
}
void CheckUsable(const v1::TrackFrame& m) {
  for (uint32_t s : m.vertex_segments()) {
    if (s == kNoSegment) continue;
    bool found = false;
    for (const auto& seg : m.segments()) found = found || seg.id() == s;
    ASSERT_TRUE(found);
  }
  EXPECT_EQ(m.points().positions_size(), 3 * m.points().track_ids_size());
}
void CheckUsable(const v1::Health&) {}
void CheckUsable(const v1::ControlRequest& m) { EXPECT_NE(m.command_case(), v1::ControlRequest::COMMAND_NOT_SET); }
void CheckUsable(const v1::ControlReply& m) { EXPECT_TRUE(m.ok() || !m.error().empty()); }
void CheckUsable(const v1::RecordingIndex& m) {
  for (const auto& e : m.entries()) {
    EXPECT_FALSE(e.chunk_file().empty());
    EXPECT_NE(e.chunk_file().front(), '/');
  }
}

template <typename T>
void Decode(std::string_view bytes, Outcomes& out) {
  ++out.attempts;
  auto parsed = ParseMessage<T>(bytes);
  if (!parsed.ok()) {
    ++out.parse_errors;
    EXPECT_TRUE(parsed.status().code() == StatusCode::kDataLoss ||
                parsed.status().code() == StatusCode::kInvalidArgument)
        << parsed.status().ToString();
    return;
  }
  Status s = Validate(*parsed);
  if (!s.ok()) {
    ++out.invalid;
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
    EXPECT_FALSE(s.message().empty());
    return;
  }
  ++out.valid;
  CheckUsable(*parsed);
}

std::string Mutate(const std::string& good, std::mt19937& rng) {
  std::string b = good;
  std::uniform_int_distribution<int> byte(0, 255);
  const int edits = 1 + static_cast<int>(rng() % 4);
  for (int e = 0; e < edits; ++e) {
    const size_t n = b.size();
    const size_t pos = n ? rng() % n : 0;
    switch (rng() % 6) {
      case 0:  // flip one bit
        if (n) b[pos] = static_cast<char>(b[pos] ^ (1 << (rng() % 8)));
        break;
      case 1:  // overwrite one byte
        if (n) b[pos] = static_cast<char>(byte(rng));
        break;
      case 2:  // insert random bytes
        b.insert(pos, std::string(1 + rng() % 8, static_cast<char>(byte(rng))));
        break;
      case 3:  // delete a range
        if (n) b.erase(pos, 1 + rng() % 16);
        break;
      case 4:  // duplicate a range (repeated fields, overlong lengths)
        if (n) b.insert(pos, b.substr(pos, 1 + rng() % 32));
        break;
      case 5:  // small varint value in a likely length or index position
        if (n) b[pos] = static_cast<char>(rng() % 16);
        break;
    }
  }
  return b;
}

template <typename T>
Outcomes Fuzz(const T& sample, uint32_t seed, int random_buffers, int mutations) {
  Outcomes out;
  const std::string good = sample.SerializeAsString();
  {
    Outcomes whole;
    Decode<T>(good, whole);
    EXPECT_EQ(whole.valid, 1) << T::descriptor()->full_name() << ": the sample must be valid";
  }
  // Every truncation.
  for (size_t len = 0; len < good.size(); ++len) Decode<T>(std::string_view(good).substr(0, len), out);
  std::mt19937 rng(seed);
  // Uniform random bytes of random length.
  for (int i = 0; i < random_buffers; ++i) {
    std::string b(rng() % 512, '\0');
    for (char& c : b) c = static_cast<char>(rng());
    Decode<T>(b, out);
  }
  // Mutations of the valid sample: these reach the semantic checks.
  for (int i = 0; i < mutations; ++i) Decode<T>(Mutate(good, rng), out);
  return out;
}

template <typename T>
void RunFuzz(const T& sample, uint32_t seed) {
  const Outcomes o = Fuzz(sample, seed, 1500, 3000);
  const std::string name = T::descriptor()->full_name();
  // Thousands of inputs, and the three outcomes all occur: if the parser or
  // the validator stopped rejecting anything, this fails.
  EXPECT_GE(o.attempts, 4500) << name;
  EXPECT_GT(o.parse_errors, 0) << name;
  EXPECT_GT(o.invalid, 0) << name;
  EXPECT_GT(o.valid, 0) << name;
  std::printf("%-30s attempts %5d  parse errors %5d  invalid %5d  valid %5d\n", name.c_str(), o.attempts,
              o.parse_errors, o.invalid, o.valid);
}

TEST(ParseFuzz, CameraInfo) { RunFuzz(SampleCameraInfo(), 1); }
TEST(ParseFuzz, Calibration) { RunFuzz(SampleCalibration(), 2); }
TEST(ParseFuzz, SilhouetteFrame) { RunFuzz(SampleSilhouetteFrame(), 3); }
TEST(ParseFuzz, ViewSet) { RunFuzz(SampleViewSet(), 4); }
TEST(ParseFuzz, MeshFrame) { RunFuzz(SampleMeshFrame(), 5); }
TEST(ParseFuzz, DracoMeshFrame) {
  v1::MeshFrame frame = SampleMeshFrame();
  ASSERT_TRUE(CompressMeshFrame(&frame).ok());
  RunFuzz(frame, 11);
}
TEST(ParseFuzz, TrackFrame) { RunFuzz(SampleTrackFrame(), 6); }
TEST(ParseFuzz, Health) { RunFuzz(SampleHealth(), 7); }
TEST(ParseFuzz, ControlRequest) { RunFuzz(SampleControlRequest(), 8); }
TEST(ParseFuzz, ControlReply) { RunFuzz(SampleControlReply(), 9); }
TEST(ParseFuzz, RecordingIndex) { RunFuzz(SampleRecordingIndex(), 10); }

}  // namespace
}  // namespace hullcast::proto
