#include "server/ws_frame.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <random>

#include "proto/draco_codec.h"
#include "tests/unit/server/synthetic_mesh.h"

namespace hullcast::server {
namespace {

using testing::SyntheticBody;
using testing::SyntheticMeshFrame;

TEST(WsFrame, RawRoundTripKeepsArraysAndStamps) {
  const TriangleMesh mesh = SyntheticBody(3);
  const auto frame = SyntheticMeshFrame(42, 1'700'000'000'000'000'000, mesh);
  WsStamps stamps = StampsFromTimes(frame.times());
  stamps[int(WsStamp::kGatewayReceived)] = 1'700'000'000'000'500'000;
  auto encoded = EncodeWsMesh(frame, stamps);
  ASSERT_TRUE(encoded.ok()) << encoded.status().ToString();
  const std::string& bytes = encoded.value();
  EXPECT_EQ(bytes.substr(0, 4), "HCMF");
  EXPECT_EQ(bytes.size() % 4, 0u);
  EXPECT_EQ(bytes.size(), kWsHeaderBytes + 12 * mesh.num_vertices() + 12 * mesh.num_faces() +
                              ((3 * mesh.num_vertices() + 3) & ~size_t{3}));
  PatchStamp(&encoded.value(), WsStamp::kGatewaySent, 1'700'000'000'000'600'000);

  auto decoded = DecodeWsMesh(encoded.value());
  ASSERT_TRUE(decoded.ok()) << decoded.status().ToString();
  const WsMeshMessage& m = decoded.value();
  EXPECT_EQ(m.frame_id, 42u);
  EXPECT_EQ(m.vertex_count, mesh.num_vertices());
  EXPECT_EQ(m.face_count, mesh.num_faces());
  EXPECT_TRUE(m.flags & kWsFlagColors);
  EXPECT_FALSE(m.flags & kWsFlagDraco);
  EXPECT_EQ(m.stamps[int(WsStamp::kTrigger)], frame.times().trigger_wall_ns());
  EXPECT_EQ(m.stamps[int(WsStamp::kPublished)], frame.times().published_wall_ns());
  EXPECT_EQ(m.stamps[int(WsStamp::kGatewayReceived)], 1'700'000'000'000'500'000);
  EXPECT_EQ(m.stamps[int(WsStamp::kGatewaySent)], 1'700'000'000'000'600'000);
  ASSERT_EQ(m.positions.size(), size_t(frame.vertices_size()));
  for (int i = 0; i < frame.vertices_size(); ++i) ASSERT_EQ(m.positions[i], frame.vertices(i));
  ASSERT_EQ(m.indices.size(), size_t(frame.faces_size()));
  for (int i = 0; i < frame.faces_size(); ++i) ASSERT_EQ(m.indices[i], frame.faces(i));
  EXPECT_EQ(std::string(m.colors.begin(), m.colors.end()), frame.colors());
}

TEST(WsFrame, NoColoursNoColourSection) {
  TriangleMesh mesh = SyntheticBody(0, 6, 8);
  mesh.colors.clear();
  auto frame = SyntheticMeshFrame(1, 0, mesh);
  auto encoded = EncodeWsMesh(frame, StampsFromTimes(frame.times()));
  ASSERT_TRUE(encoded.ok());
  EXPECT_EQ(encoded.value().size(), kWsHeaderBytes + 12 * mesh.num_vertices() + 12 * mesh.num_faces());
  auto m = DecodeWsMesh(encoded.value());
  ASSERT_TRUE(m.ok());
  EXPECT_FALSE(m.value().flags & kWsFlagColors);
  EXPECT_TRUE(m.value().colors.empty());
}

TEST(WsFrame, DracoIsSmallerAndDecodesToTheSameMesh) {
  const TriangleMesh mesh = SyntheticBody(5);
  const auto frame = SyntheticMeshFrame(7, 1'000'000'000, mesh);
  const WsStamps stamps = StampsFromTimes(frame.times());
  auto raw = EncodeWsMesh(frame, stamps);
  auto draco = EncodeWsMeshDraco(frame, stamps);
  ASSERT_TRUE(raw.ok() && draco.ok()) << draco.status().ToString();
  // Sequential coder (order kept), 14-bit positions: about 2.6x on this mesh.
  EXPECT_LT(draco.value().size() * 2, raw.value().size()) << "raw " << raw.value().size() << " draco " << draco.value().size();
  auto m = DecodeWsMesh(draco.value());
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  EXPECT_TRUE(m.value().flags & kWsFlagDraco);
  EXPECT_EQ(m.value().vertex_count, mesh.num_vertices());
  auto decoded = proto::DecodeDraco(m.value().draco);
  ASSERT_TRUE(decoded.ok()) << decoded.status().ToString();
  ASSERT_EQ(decoded.value().num_vertices(), mesh.num_vertices());
  ASSERT_EQ(decoded.value().num_faces(), mesh.num_faces());
  // Sequential coder: vertex order kept; 14-bit quantisation over ~1.8 m.
  for (size_t i = 0; i < mesh.num_vertices(); ++i)
    ASSERT_LT((decoded.value().positions[i] - mesh.positions[i]).norm(), 2e-4) << i;
}

// The empty stage gives empty hulls: a Draco client gets an empty RAW frame
// (Draco itself crashes on zero vertices), never a crash of the gateway.
TEST(WsFrame, EmptyMeshForADracoClientIsAnEmptyRawFrame) {
  TriangleMesh empty;
  const auto frame = SyntheticMeshFrame(3, 1'000'000'000, empty);
  auto draco = EncodeWsMeshDraco(frame, StampsFromTimes(frame.times()));
  ASSERT_TRUE(draco.ok()) << draco.status().ToString();
  auto m = DecodeWsMesh(draco.value());
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  EXPECT_FALSE(m.value().flags & kWsFlagDraco);
  EXPECT_EQ(m.value().frame_id, 3u);
  EXPECT_EQ(m.value().vertex_count, 0u);
  EXPECT_EQ(m.value().face_count, 0u);
}

TEST(WsFrame, InconsistentFrameIsRefused) {
  auto frame = SyntheticMeshFrame(1, 0, SyntheticBody(0, 6, 8));
  frame.set_faces(0, 1'000'000);  // index out of range
  EXPECT_FALSE(EncodeWsMesh(frame, {}).ok());
  EXPECT_FALSE(EncodeJsonMesh(frame, {}).ok());
}

TEST(WsFrame, JsonBaselineParsesBack) {
  const TriangleMesh mesh = SyntheticBody(0, 4, 5);
  auto frame = SyntheticMeshFrame(9, 123, mesh);
  auto json = EncodeJsonMesh(frame, StampsFromTimes(frame.times()));
  ASSERT_TRUE(json.ok());
  EXPECT_THAT(json.value(), ::testing::StartsWith("{\"type\":\"mesh\",\"frame_id\":9,"));
  EXPECT_THAT(json.value(), ::testing::HasSubstr("\"published\":123"));
  // Number of commas in the vertex array = 3V - 1.
  const size_t a = json.value().find("\"vertices\":[") + 12, b = json.value().find(']', a);
  EXPECT_EQ(std::count(json.value().begin() + a, json.value().begin() + b, ','), long(3 * mesh.num_vertices() - 1));
}

TEST(WsFrame, TrackRoundTrip) {
  proto::v1::TrackFrame t;
  t.set_schema_version(proto::kSchemaVersion);
  t.set_frame_id(11);
  t.set_vertex_count(4);
  for (uint32_t s : {0u, 0u, 3u, proto::kNoSegment}) t.add_vertex_segments(s);
  for (uint32_t id : {0u, 3u}) {
    auto* s = t.add_segments();
    s->set_id(id);
    s->set_reliability(id == 0 ? 0.9f : 0.5f);
    for (double r : {1, 0, 0, 0, 1, 0, 0, 0, 1}) s->mutable_frame_from_seed()->add_rotation(r);
    for (int k = 0; k < 3; ++k) s->mutable_frame_from_seed()->add_translation(0);
  }
  t.mutable_mesh_times()->set_trigger_wall_ns(100);
  auto encoded = EncodeWsTrack(t, 500);
  ASSERT_TRUE(encoded.ok()) << encoded.status().ToString();
  auto m = DecodeWsTrack(encoded.value());
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  EXPECT_EQ(m.value().frame_id, 11u);
  EXPECT_THAT(m.value().vertex_segments, ::testing::ElementsAre(0u, 0u, 3u, proto::kNoSegment));
  EXPECT_THAT(m.value().segment_ids, ::testing::ElementsAre(0u, 3u));
  EXPECT_FLOAT_EQ(m.value().reliabilities[0], 0.9f);
  EXPECT_EQ(m.value().stamps[int(WsStamp::kTrigger)], 100);
  EXPECT_EQ(m.value().stamps[int(WsStamp::kGatewayReceived)], 500);
}

TEST(WsFrame, HealthJson) {
  proto::v1::Health h;
  h.set_schema_version(proto::kSchemaVersion);
  h.set_source("capture@local");
  auto* c = h.add_cameras();
  c->set_id("cam00");
  c->set_up(true);
  c->set_drops(3);
  auto json = EncodeHealthJson(h);
  ASSERT_TRUE(json.ok());
  EXPECT_THAT(json.value(), ::testing::StartsWith("{\"type\":\"health\",\"health\":{"));
  EXPECT_THAT(json.value(), ::testing::HasSubstr("\"cam00\""));
  EXPECT_THAT(json.value(), ::testing::HasSubstr("\"up\":true"));
}

TEST(WsFrame, DecoderRejectsTruncatedAndRandomInput) {
  const auto frame = SyntheticMeshFrame(1, 0, SyntheticBody(0, 8, 10));
  auto encoded = EncodeWsMesh(frame, {});
  ASSERT_TRUE(encoded.ok());
  const std::string good = encoded.value();
  for (size_t n : {size_t{0}, size_t{3}, size_t{31}, kWsHeaderBytes, good.size() - 1})
    EXPECT_FALSE(DecodeWsMesh(std::string_view(good).substr(0, n)).ok()) << n;
  std::string bad_magic = good;
  bad_magic[0] = 'X';
  EXPECT_FALSE(DecodeWsMesh(bad_magic).ok());
  std::string huge_count = good;
  const uint32_t big = 0x40000000;
  std::memcpy(huge_count.data() + 16, &big, 4);
  EXPECT_FALSE(DecodeWsMesh(huge_count).ok());

  // Seeded fuzz: random byte flips never crash and never decode to an
  // out-of-range index.
  std::mt19937 rng(6);
  for (int iter = 0; iter < 3000; ++iter) {
    std::string s = good;
    const int flips = 1 + rng() % 8;
    for (int k = 0; k < flips; ++k) s[rng() % std::min<size_t>(s.size(), 64 + rng() % s.size())] = char(rng());
    if (rng() % 4 == 0) s.resize(rng() % s.size());
    auto m = DecodeWsMesh(s);
    if (m.ok() && !(m.value().flags & kWsFlagDraco)) {
      for (uint32_t i : m.value().indices) ASSERT_LT(i, m.value().vertex_count);
    }
    (void)DecodeWsTrack(s);
  }
}

TEST(WsFrame, EncodingNames) {
  EXPECT_EQ(ParseWsEncoding("draco").value(), WsEncoding::kDraco);
  EXPECT_EQ(ParseWsEncoding("").value(), WsEncoding::kRaw);
  EXPECT_FALSE(ParseWsEncoding("gzip").ok());
  EXPECT_STREQ(WsStampName(WsStamp::kGatewaySent), "gateway_sent");
}

}  // namespace
}  // namespace hullcast::server
