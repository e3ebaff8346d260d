#include "proto/draco_codec.h"

#include <cmath>
#include <random>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/unit/proto/samples.h"

namespace hullcast::proto {
namespace {

using ::testing::HasSubstr;
using namespace hullcast::proto::testing;

// Closed UV sphere of radius r: (rings-1)*segments + 2 vertices.
TriangleMesh Sphere(int rings, int segments, double r) {
  TriangleMesh m;
  const VertexId north = m.AddVertex({0, 0, r});
  for (int i = 1; i < rings; ++i) {
    const double theta = M_PI * i / rings;
    for (int j = 0; j < segments; ++j) {
      const double phi = 2 * M_PI * j / segments;
      m.AddVertex({r * std::sin(theta) * std::cos(phi), r * std::sin(theta) * std::sin(phi), r * std::cos(theta)});
    }
  }
  const VertexId south = m.AddVertex({0, 0, -r});
  auto at = [&](int ring, int seg) { return VertexId(1 + (ring - 1) * segments + (seg % segments)); };
  for (int j = 0; j < segments; ++j) m.AddFace(north, at(1, j), at(1, j + 1));
  for (int i = 1; i + 1 < rings; ++i) {
    for (int j = 0; j < segments; ++j) {
      m.AddFace(at(i, j), at(i + 1, j), at(i + 1, j + 1));
      m.AddFace(at(i, j), at(i + 1, j + 1), at(i, j + 1));
    }
  }
  for (int j = 0; j < segments; ++j) m.AddFace(south, at(rings - 1, j + 1), at(rings - 1, j));
  for (size_t v = 0; v < m.num_vertices(); ++v) {
    m.colors.push_back({static_cast<uint8_t>(v % 251), static_cast<uint8_t>((v * 7) % 253), static_cast<uint8_t>(200)});
  }
  return m;
}

TEST(DracoCodec, SequentialKeepsOrderWithinQuantization) {
  const TriangleMesh mesh = Sphere(40, 60, 0.8);
  DracoOptions options;
  options.position_bits = 14;
  auto bytes = EncodeDraco(mesh, options);
  ASSERT_TRUE(bytes.ok()) << bytes.status().ToString();
  auto back = DecodeDraco(*bytes);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  ASSERT_EQ(back->num_vertices(), mesh.num_vertices());
  ASSERT_EQ(back->num_faces(), mesh.num_faces());
  EXPECT_EQ(back->faces, mesh.faces);  // same ids: TrackFrame indices stay valid
  // Quantization step: bounding box extent / 2^14 per axis.
  const double step = 1.6 / (1 << 14);
  double max_err = 0;
  for (size_t i = 0; i < mesh.num_vertices(); ++i) {
    max_err = std::max(max_err, (back->positions[i] - mesh.positions[i]).cwiseAbs().maxCoeff());
    ASSERT_EQ(back->colors[i], mesh.colors[i]) << i;
  }
  EXPECT_LE(max_err, step);
  const size_t raw = mesh.num_vertices() * 15 + mesh.num_faces() * 12;
  std::printf("sphere %zu vertices: raw %zu bytes, draco sequential %zu bytes (%.1fx), max error %.2e m\n",
              mesh.num_vertices(), raw, bytes->size(), double(raw) / bytes->size(), max_err);
  EXPECT_LT(bytes->size(), raw / 2);
}

TEST(DracoCodec, EdgebreakerCompressesMoreAndKeepsTheSurface) {
  const TriangleMesh mesh = Sphere(40, 60, 0.8);
  DracoOptions seq, eb;
  eb.preserve_order = false;
  auto a = EncodeDraco(mesh, seq);
  auto b = EncodeDraco(mesh, eb);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_LT(b->size(), a->size());
  auto back = DecodeDraco(*b);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(back->num_vertices(), mesh.num_vertices());
  EXPECT_EQ(back->num_faces(), mesh.num_faces());
  // Same surface: compare the signed volume (divergence theorem) directly.
  auto volume = [](const TriangleMesh& m) {
    double v = 0;
    for (const auto& f : m.faces) v += m.position(f[0]).dot(m.position(f[1]).cross(m.position(f[2]))) / 6;
    return v;
  };
  EXPECT_NEAR(volume(*back), volume(mesh), 1e-3 * std::abs(volume(mesh)));
}

TEST(DracoCodec, MeshFrameRoundTripAndErrors) {
  v1::MeshFrame frame = SampleMeshFrame();
  ASSERT_TRUE(CompressMeshFrame(&frame).ok());
  EXPECT_EQ(frame.encoding(), v1::GEOMETRY_ENCODING_DRACO);
  EXPECT_EQ(frame.vertices_size(), 0);
  EXPECT_FALSE(frame.draco().empty());
  auto parsed = ParseAndValidate<v1::MeshFrame>(frame.SerializeAsString());
  ASSERT_TRUE(parsed.ok()) << parsed.status().ToString();
  auto mesh = MeshFromProto(*parsed);
  ASSERT_TRUE(mesh.ok()) << mesh.status().ToString();
  const TriangleMesh cube = SampleMesh();
  ASSERT_EQ(mesh->num_vertices(), cube.num_vertices());
  for (size_t i = 0; i < cube.num_vertices(); ++i) {
    EXPECT_NEAR((mesh->positions[i] - cube.positions[i]).norm(), 0, 1e-4);
    EXPECT_EQ(mesh->colors[i], cube.colors[i]);
  }
  ASSERT_TRUE(DecompressMeshFrame(&*parsed).ok());
  EXPECT_EQ(parsed->encoding(), v1::GEOMETRY_ENCODING_RAW);
  EXPECT_EQ(parsed->faces_size(), 36);
  EXPECT_TRUE(parsed->draco().empty());
  EXPECT_TRUE(Validate(*parsed).ok());

  TriangleMesh broken = cube;
  broken.faces[0][1] = VertexId(99);
  EXPECT_THAT(EncodeDraco(broken).status().message(), HasSubstr("vertex 99"));
  EXPECT_FALSE(EncodeDraco(cube, DracoOptions{0}).ok());
  // Draco itself crashes on a mesh without vertices: refused before it.
  EXPECT_THAT(EncodeDraco(TriangleMesh{}).status().message(), HasSubstr("empty mesh"));
  v1::MeshFrame empty;
  EXPECT_FALSE(CompressMeshFrame(&empty).ok());
  EXPECT_EQ(DecodeDraco("").status().code(), StatusCode::kDataLoss);
  EXPECT_EQ(DecodeDraco("DRACO\x02\x02garbage").status().code(), StatusCode::kDataLoss);
}

// Draco payloads come from the network: truncated and mutated payloads must
// decode to an error or a consistent mesh.
TEST(DracoCodec, FuzzedPayloadsNeverCrash) {
  for (bool preserve : {true, false}) {
    DracoOptions o;
    o.preserve_order = preserve;
    const std::string good = EncodeDraco(Sphere(6, 8, 1.0), o).value();
    std::mt19937 rng(preserve ? 11 : 12);
    int errors = 0, decoded = 0;
    auto check = [&](const std::string& b) {
      auto m = DecodeDraco(b);
      if (!m.ok()) {
        EXPECT_EQ(m.status().code(), StatusCode::kDataLoss);
        ++errors;
        return;
      }
      ++decoded;
      for (const auto& f : m->faces) {
        for (VertexId v : f) ASSERT_LT(v.value, m->num_vertices());
      }
      EXPECT_TRUE(m->colors.empty() || m->colors.size() == m->num_vertices());
    };
    for (size_t len = 0; len < good.size(); ++len) check(good.substr(0, len));
    for (int i = 0; i < 3000; ++i) {
      std::string b = good;
      const int edits = 1 + static_cast<int>(rng() % 3);
      for (int e = 0; e < edits; ++e) {
        const size_t pos = rng() % b.size();
        if (rng() % 2) {
          b[pos] = static_cast<char>(b[pos] ^ (1 << (rng() % 8)));
        } else {
          b[pos] = static_cast<char>(rng());
        }
      }
      check(b);
    }
    EXPECT_GT(errors, 0);
    EXPECT_GT(decoded, 0);
    std::printf("draco %s: %d errors, %d decoded\n", preserve ? "sequential" : "edgebreaker", errors, decoded);
  }
}

}  // namespace
}  // namespace hullcast::proto
