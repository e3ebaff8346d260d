// Tests for mesh_io: bit-exact round trips for PLY (ASCII and binary), OFF and
// OBJ; hand-written files exercising the optional parts of each format; error
// messages for malformed files; seeded random/truncated/mutated inputs that must
// come back as errors without crashing; and the dino-sparse reference hull.
#include "core/mesh_io.h"

#include <bit>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <random>
#include <sstream>

#include <unistd.h>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace hullcast {
namespace {

using ::testing::HasSubstr;

VertexId V(uint32_t i) { return VertexId(i); }

// Doubles that stress decimal round trips: many digits, tiny, huge, subnormal, negative zero.
double AwkwardDouble(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  switch (rng() % 8) {
    case 0: return std::ldexp(u(rng), -1040);  // subnormal range
    case 1: return std::ldexp(u(rng), 900);
    case 2: return -0.0;
    case 3: return 0.1 + u(rng) * 1e-12;
    case 4: return std::bit_cast<double>((rng() & 0x7fefffffffffffffull));  // any finite positive bits
    default: return u(rng) * 1000.0;
  }
}

TriangleMesh RandomMesh(uint64_t seed, bool normals, bool colors, bool attributes, size_t nv = 50, size_t nf = 80) {
  std::mt19937_64 rng(seed);
  TriangleMesh m;
  for (size_t i = 0; i < nv; ++i) m.AddVertex({AwkwardDouble(rng), AwkwardDouble(rng), AwkwardDouble(rng)});
  for (size_t f = 0; f < nf; ++f) {
    m.AddFace(V(rng() % nv), V(rng() % nv), V(rng() % nv));
  }
  if (normals) {
    for (size_t i = 0; i < nv; ++i) m.normals.emplace_back(AwkwardDouble(rng), AwkwardDouble(rng), AwkwardDouble(rng));
  }
  if (colors) {
    for (size_t i = 0; i < nv; ++i) {
      m.colors.push_back({static_cast<uint8_t>(rng()), static_cast<uint8_t>(rng()), static_cast<uint8_t>(rng())});
    }
  }
  if (attributes) {
    auto& part = m.int_attributes["part"];
    auto& segment = m.int_attributes["segment"];
    for (size_t i = 0; i < nv; ++i) {
      part.push_back(static_cast<int32_t>(rng()));
      segment.push_back(static_cast<int32_t>(rng() % 7) - 3);
    }
    m.int_attributes["part"][0] = std::numeric_limits<int32_t>::min();
    m.int_attributes["part"][1] = std::numeric_limits<int32_t>::max();
  }
  return m;
}

// Bitwise equality of doubles (distinguishes -0.0 from 0.0).
bool SameBits(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  for (int k = 0; k < 3; ++k) {
    if (std::bit_cast<uint64_t>(a[k]) != std::bit_cast<uint64_t>(b[k])) return false;
  }
  return true;
}

void ExpectIdentical(const TriangleMesh& a, const TriangleMesh& b, bool compare_attributes = true) {
  ASSERT_EQ(a.positions.size(), b.positions.size());
  for (size_t i = 0; i < a.positions.size(); ++i) {
    ASSERT_TRUE(SameBits(a.positions[i], b.positions[i]))
        << "vertex " << i << ": " << a.positions[i].transpose() << " vs " << b.positions[i].transpose();
  }
  ASSERT_EQ(a.normals.size(), b.normals.size());
  for (size_t i = 0; i < a.normals.size(); ++i) ASSERT_TRUE(SameBits(a.normals[i], b.normals[i])) << "normal " << i;
  EXPECT_EQ(a.colors, b.colors);
  EXPECT_EQ(a.faces, b.faces);
  if (compare_attributes) EXPECT_EQ(a.int_attributes, b.int_attributes);
}

std::string TempPath(const std::string& leaf) {
  return (std::filesystem::path(::testing::TempDir()) / ("hullcast_mesh_io_" + std::to_string(::getpid()) + "_" + leaf))
      .string();
}

// ---------------------------------------------------------------- round trips

TEST(MeshIoRoundTrip, PlyBinaryIsBitExact) {
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    const TriangleMesh m = RandomMesh(seed, seed % 2, seed % 3 != 0, true);
    auto encoded = EncodePly(m, PlyFormat::kBinaryLittleEndian);
    ASSERT_TRUE(encoded.ok()) << encoded.status().ToString();
    auto back = ParsePly(*encoded, "rt.ply");
    ASSERT_TRUE(back.ok()) << back.status().ToString();
    ExpectIdentical(m, *back);
  }
}

TEST(MeshIoRoundTrip, PlyAsciiIsBitExact) {
  for (uint64_t seed = 10; seed <= 15; ++seed) {
    const TriangleMesh m = RandomMesh(seed, seed % 2, seed % 3 != 0, true);
    auto encoded = EncodePly(m, PlyFormat::kAscii);
    ASSERT_TRUE(encoded.ok()) << encoded.status().ToString();
    EXPECT_THAT(*encoded, HasSubstr("format ascii 1.0"));
    auto back = ParsePly(*encoded, "rt.ply");
    ASSERT_TRUE(back.ok()) << back.status().ToString();
    ExpectIdentical(m, *back);
  }
}

TEST(MeshIoRoundTrip, OffIsBitExact) {
  for (uint64_t seed = 20; seed <= 25; ++seed) {
    const TriangleMesh m = RandomMesh(seed, seed % 2, seed % 3 != 0, false);
    auto encoded = EncodeOff(m);
    ASSERT_TRUE(encoded.ok());
    auto back = ParseOff(*encoded, "rt.off");
    ASSERT_TRUE(back.ok()) << back.status().ToString();
    ExpectIdentical(m, *back);
  }
}

TEST(MeshIoRoundTrip, ObjIsBitExact) {
  for (uint64_t seed = 30; seed <= 35; ++seed) {
    TriangleMesh m = RandomMesh(seed, seed % 2, seed % 3 != 0, false);
    // OBJ stores a normal per corner reference; every vertex must be used by a
    // face for its normal to come back, so add one face touching all.
    for (uint32_t i = 0; i + 2 < m.num_vertices(); i += 3) m.AddFace(V(i), V(i + 1), V(i + 2));
    m.AddFace(V(static_cast<uint32_t>(m.num_vertices()) - 1), V(0), V(1));
    m.AddFace(V(static_cast<uint32_t>(m.num_vertices()) - 2), V(0), V(1));
    auto encoded = EncodeObj(m);
    ASSERT_TRUE(encoded.ok());
    auto back = ParseObj(*encoded, "rt.obj");
    ASSERT_TRUE(back.ok()) << back.status().ToString();
    ExpectIdentical(m, *back);
  }
}

TEST(MeshIoRoundTrip, FilesByExtensionAndStreams) {
  const TriangleMesh m = RandomMesh(99, true, true, true);
  for (const char* ext : {"ply", "off", "obj", "PLY"}) {
    const std::string path = TempPath(std::string("mesh.") + ext);
    ASSERT_TRUE(WriteMesh(path, m).ok()) << path;
    auto back = ReadMesh(path);
    ASSERT_TRUE(back.ok()) << back.status().ToString();
    EXPECT_EQ(back->num_vertices(), m.num_vertices());
    EXPECT_EQ(back->faces, m.faces);
    for (size_t i = 0; i < m.num_vertices(); ++i) ASSERT_TRUE(SameBits(back->positions[i], m.positions[i]));
    if (std::string(ext) != "obj") EXPECT_EQ(back->colors, m.colors);
    std::filesystem::remove(path);
  }
  const std::string ascii = TempPath("ascii.ply");
  ASSERT_TRUE(WritePly(ascii, m, PlyFormat::kAscii).ok());
  auto a = ReadPly(ascii);
  ASSERT_TRUE(a.ok()) << a.status().ToString();
  ExpectIdentical(m, *a);
  std::filesystem::remove(ascii);

  std::stringstream ss;
  ASSERT_TRUE(WritePly(ss, m, PlyFormat::kBinaryLittleEndian).ok());
  auto s = ReadPly(ss, "stream");
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  ExpectIdentical(m, *s);
  std::stringstream so;
  ASSERT_TRUE(WriteOff(so, m).ok());
  ASSERT_TRUE(ReadOff(so).ok());
  std::stringstream sj;
  ASSERT_TRUE(WriteObj(sj, m).ok());
  ASSERT_TRUE(ReadObj(sj).ok());

  EXPECT_EQ(ReadMesh(TempPath("missing.ply")).status().code(), StatusCode::kNotFound);
  EXPECT_EQ(ReadMesh(TempPath("mesh.stl")).status().code(), StatusCode::kInvalidArgument);
  EXPECT_FALSE(WriteMesh(TempPath("mesh.stl"), m).ok());
  EXPECT_EQ(WriteMesh("/nonexistent-dir/x.ply", m).code(), StatusCode::kIoError);
}

TEST(MeshIoRoundTrip, WritersRejectInconsistentMeshes) {
  TriangleMesh m = RandomMesh(5, false, false, false);
  m.AddFace(V(0), V(1), V(1000));
  EXPECT_EQ(EncodePly(m).status().code(), StatusCode::kInvalidArgument);
  EXPECT_FALSE(EncodeOff(m).ok());
  EXPECT_FALSE(EncodeObj(m).ok());
  TriangleMesh n = RandomMesh(5, false, false, false);
  n.int_attributes["bad name"] = std::vector<int32_t>(n.num_vertices(), 0);
  EXPECT_FALSE(EncodePly(n).ok());
}

TEST(MeshIoRoundTrip, TopologyPreservedThroughFiles) {
  // A closed torus written and read back analyses the same.
  TriangleMesh torus;
  const int n = 16, mm = 8;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < mm; ++j) {
      const double u = 2 * std::numbers::pi * i / n, v = 2 * std::numbers::pi * j / mm;
      torus.AddVertex({(2 + 0.5 * std::cos(v)) * std::cos(u), (2 + 0.5 * std::cos(v)) * std::sin(u), 0.5 * std::sin(v)});
    }
  const auto id = [&](int i, int j) { return V(static_cast<uint32_t>(((i + n) % n) * mm + (j + mm) % mm)); };
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < mm; ++j) {
      torus.AddFace(id(i, j), id(i + 1, j), id(i + 1, j + 1));
      torus.AddFace(id(i, j), id(i + 1, j + 1), id(i, j + 1));
    }
  for (const auto& encoded : {EncodePly(torus), EncodePly(torus, PlyFormat::kAscii), EncodeOff(torus)}) {
    ASSERT_TRUE(encoded.ok());
    auto back = encoded->rfind("ply", 0) == 0 ? ParsePly(*encoded) : ParseOff(*encoded);
    ASSERT_TRUE(back.ok());
    const TopologyReport r = AnalyzeTopology(*back);
    EXPECT_EQ(r.euler_characteristic, 0);
    EXPECT_TRUE(r.closed && r.manifold && r.oriented) << r.ToString();
  }
}

// ---------------------------------------------------------------- hand-written files

TEST(MeshIoPly, AsciiWithOptionalPartsAndPolygons) {
  const std::string ply =
      "ply\r\n"
      "format ascii 1.0\n"
      "comment made by hand\n"
      "obj_info nothing\n"
      "element vertex 5\n"
      "property float x\n"
      "property float y\n"
      "property float z\n"
      "property float quality\n"
      "property short part\n"
      "property uchar red\n"
      "property uchar green\n"
      "property uchar blue\n"
      "property uchar alpha\n"
      "element face 2\n"
      "property uchar flags\n"
      "property list uchar uint vertex_index\n"
      "element edge 1\n"
      "property int vertex1\n"
      "property int vertex2\n"
      "end_header\n"
      "0 0 0 0.5 -3 255 0 0 128\n"
      "1 0 0 0.5 7 0 255 0 128\n"
      "1 1 0 0.5 7 0 0 255 128\n"
      "\n"
      "0 1 0 0.5 7 1 2 3 128\n"
      "0.5 0.5 1 0.5 7 4 5 6 128\n"
      "0 4 0 1 2 3\n"
      "9 3 0 1 4\n"
      "0 1\n";
  auto m = ParsePly(ply, "hand.ply");
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  EXPECT_EQ(m->num_vertices(), 5u);
  ASSERT_EQ(m->num_faces(), 3u);  // quad fanned into two + a triangle
  EXPECT_EQ(m->faces[0], (Triangle{V(0), V(1), V(2)}));
  EXPECT_EQ(m->faces[1], (Triangle{V(0), V(2), V(3)}));
  EXPECT_EQ(m->faces[2], (Triangle{V(0), V(1), V(4)}));
  EXPECT_EQ(m->positions[4], Eigen::Vector3d(0.5, 0.5, 1));
  EXPECT_EQ(m->colors[3], (Rgb8{1, 2, 3}));
  ASSERT_EQ(m->int_attributes.count("part"), 1u);
  EXPECT_EQ(m->int_attributes.at("part"), (std::vector<int32_t>{-3, 7, 7, 7, 7}));
  EXPECT_EQ(m->int_attributes.at("alpha")[0], 128);
  EXPECT_EQ(m->int_attributes.count("quality"), 0u);  // float extras are skipped
  EXPECT_FALSE(m->has_normals());
  EXPECT_TRUE(m->IsConsistent());
}

// Builds binary PLY bodies with any endianness.
class BinaryWriter {
 public:
  explicit BinaryWriter(bool big) : big_(big) {}
  template <typename T>
  BinaryWriter& Put(T v) {
    char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    if (big_ == (std::endian::native == std::endian::little)) std::reverse(b, b + sizeof(T));
    data_.append(b, sizeof(T));
    return *this;
  }
  const std::string& data() const { return data_; }

 private:
  bool big_;
  std::string data_;
};

TEST(MeshIoPly, BinaryAllIntegerTypesBothEndiannesses) {
  for (bool big : {false, true}) {
    std::string ply = std::string("ply\nformat ") + (big ? "binary_big_endian" : "binary_little_endian") +
                      " 1.0\n"
                      "element vertex 3\n"
                      "property double x\nproperty float y\nproperty int z\n"
                      "property float nx\nproperty float ny\nproperty float nz\n"
                      "property char a_char\nproperty uchar a_uchar\nproperty short a_short\n"
                      "property ushort a_ushort\nproperty int a_int\nproperty uint a_uint\n"
                      "property list uchar int ignored_list\n"
                      "element face 1\n"
                      "property list int int vertex_indices\n"
                      "end_header\n";
    BinaryWriter w(big);
    for (int i = 0; i < 3; ++i) {
      w.Put<double>(0.1 * i).Put<float>(1.5f * i).Put<int32_t>(-i);
      w.Put<float>(0).Put<float>(0).Put<float>(1);
      w.Put<int8_t>(static_cast<int8_t>(-100 - i)).Put<uint8_t>(200).Put<int16_t>(-30000).Put<uint16_t>(60000);
      w.Put<int32_t>(-2000000000).Put<uint32_t>(2000000000u + i);
      w.Put<uint8_t>(2).Put<int32_t>(5).Put<int32_t>(6);
    }
    w.Put<int32_t>(3).Put<int32_t>(2).Put<int32_t>(1).Put<int32_t>(0);
    auto m = ParsePly(ply + w.data(), "bin.ply");
    ASSERT_TRUE(m.ok()) << m.status().ToString();
    ASSERT_EQ(m->num_vertices(), 3u);
    EXPECT_EQ(m->positions[1], Eigen::Vector3d(0.1, 1.5, -1));
    EXPECT_EQ(m->normals[2], Eigen::Vector3d(0, 0, 1));
    EXPECT_EQ(m->int_attributes.at("a_char")[2], -102);
    EXPECT_EQ(m->int_attributes.at("a_uchar")[0], 200);
    EXPECT_EQ(m->int_attributes.at("a_short")[0], -30000);
    EXPECT_EQ(m->int_attributes.at("a_ushort")[0], 60000);
    EXPECT_EQ(m->int_attributes.at("a_int")[0], -2000000000);
    EXPECT_EQ(m->int_attributes.at("a_uint")[1], 2000000001);
    EXPECT_EQ(m->int_attributes.count("ignored_list"), 0u);
    ASSERT_EQ(m->num_faces(), 1u);
    EXPECT_EQ(m->faces[0], (Triangle{V(2), V(1), V(0)}));
  }
}

TEST(MeshIoPly, UintAttributeBeyondInt32IsAnError) {
  std::string ply =
      "ply\nformat binary_little_endian 1.0\nelement vertex 1\n"
      "property float x\nproperty float y\nproperty float z\nproperty uint id\nend_header\n";
  BinaryWriter w(false);
  w.Put<float>(0).Put<float>(0).Put<float>(0).Put<uint32_t>(3000000000u);
  auto m = ParsePly(ply + w.data(), "big.ply");
  ASSERT_FALSE(m.ok());
  EXPECT_THAT(m.status().message(), HasSubstr("int32"));
}

TEST(MeshIoPly, PointCloudWithoutFaces) {
  auto m = ParsePly("ply\nformat ascii 1.0\nelement vertex 2\nproperty double x\nproperty double y\n"
                    "property double z\nend_header\n1 2 3\n4 5 6\n");
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  EXPECT_EQ(m->num_vertices(), 2u);
  EXPECT_EQ(m->num_faces(), 0u);
}

TEST(MeshIoOff, CommentsColoursPolygonsAndVariants) {
  const std::string off =
      "# leading comment\n"
      "COFF\n"
      "\n"
      "4 2 0   # counts\n"
      "0 0 0 255 0 0 255\n"
      "1 0 0 0 255 0\n"
      "1 1 0 0 0 255 255\n"
      "0 1 0 10 20 30 40   # trailing comment\n"
      "4 0 1 2 3\n"
      "3 0 2 1 0.5 0.5 0.5 1\n";
  auto m = ParseOff(off, "hand.off");
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  EXPECT_EQ(m->num_vertices(), 4u);
  EXPECT_EQ(m->num_faces(), 3u);
  EXPECT_EQ(m->colors[1], (Rgb8{0, 255, 0}));
  EXPECT_EQ(m->colors[3], (Rgb8{10, 20, 30}));
  EXPECT_EQ(m->faces[1], (Triangle{V(0), V(2), V(3)}));

  // Float colours (Geomview style), counts on the keyword line.
  auto f = ParseOff("COFF 1 0 0\n0 0 0 1.0 0.5 0.0 1.0\n", "floats.off");
  ASSERT_TRUE(f.ok()) << f.status().ToString();
  EXPECT_EQ(f->colors[0], (Rgb8{255, 128, 0}));

  // No keyword at all; normals with NOFF.
  auto k = ParseOff("3 1 3\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", "bare.off");
  ASSERT_TRUE(k.ok()) << k.status().ToString();
  EXPECT_EQ(k->num_faces(), 1u);
  auto n = ParseOff("NOFF\n1 0 0\n1 2 3 0 0 1\n", "normals.off");
  ASSERT_TRUE(n.ok()) << n.status().ToString();
  EXPECT_EQ(n->normals[0], Eigen::Vector3d(0, 0, 1));
}

TEST(MeshIoObj, FaceFormsNegativeIndicesAndSkippedStatements) {
  const std::string obj =
      "# comment\n"
      "mtllib x.mtl\n"
      "o thing\n"
      "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0 1.0\n"
      "vt 0 0\n"
      "vn 0 0 1\n"
      "usemtl red\n"
      "s off\n"
      "f 1/1/1 2/1/1 3/1/1 4/1/1\n"
      "f -4 -2 -1\n"
      "f 1//1 3//1 4//1\n";
  auto m = ParseObj(obj, "hand.obj");
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  EXPECT_EQ(m->num_vertices(), 4u);
  ASSERT_EQ(m->num_faces(), 4u);
  EXPECT_EQ(m->faces[2], (Triangle{V(0), V(2), V(3)}));
  ASSERT_TRUE(m->has_normals());
  EXPECT_EQ(m->normals[1], Eigen::Vector3d(0, 0, 1));
  EXPECT_FALSE(m->has_colors());
}

// ---------------------------------------------------------------- error messages

struct ErrorCase {
  const char* what;
  std::string data;
  StatusCode code;
  std::vector<std::string> message_parts;
};

TEST(MeshIoErrors, PlyMessagesNameFileLineAndProblem) {
  const std::string head =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty double x\nproperty double y\nproperty double z\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n";  // 9 header lines
  const std::vector<ErrorCase> cases = {
      {"not ply", "plx\n", StatusCode::kInvalidArgument, {"bad.ply", "not a PLY file"}},
      {"no end_header", "ply\nformat ascii 1.0\nelement vertex 1\n", StatusCode::kInvalidArgument,
       {"bad.ply", "end_header"}},
      {"bad type", "ply\nformat ascii 1.0\nelement vertex 1\nproperty quad x\nend_header\n",
       StatusCode::kInvalidArgument, {"bad.ply", "header line 4", "unknown property type 'quad'"}},
      {"bad format", "ply\nformat ebcdic 1.0\nend_header\n", StatusCode::kInvalidArgument,
       {"header line 2", "unknown format"}},
      {"no z", "ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\nend_header\n",
       StatusCode::kInvalidArgument, {"lacks x, y or z"}},
      {"non-numeric", head + "0 0 0\n1 zero 0\n0 1 0\n3 0 1 2\n", StatusCode::kInvalidArgument,
       {"bad.ply", "line 11", "vertex 1", "expected a number", "'zero'"}},
      {"index out of range", head + "0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n", StatusCode::kInvalidArgument,
       {"bad.ply", "line 13", "face 0", "vertex index 3 out of range"}},
      {"too few values", head + "0 0 0\n1 0\n0 1 0\n3 0 1 2\n", StatusCode::kInvalidArgument,
       {"line 11", "vertex 1", "too few values"}},
      {"too few lines", head + "0 0 0\n1 0 0\n", StatusCode::kDataLoss, {"file ends after line 11", "expected 3 vertex"}},
      {"file ends", head + "0 0 0\n1 0 0\n0 1 0\n", StatusCode::kDataLoss, {"file ends", "expected 1 face"}},
      {"extra data", head + "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0 1 2\n", StatusCode::kInvalidArgument,
       {"line 14", "after the last element"}},
      {"too many values", head + "0 0 0 0\n", StatusCode::kInvalidArgument, {"line 10", "too many values"}},
      {"two-vertex face", head + "0 0 0\n1 0 0\n0 1 0\n2 0 1\n", StatusCode::kInvalidArgument,
       {"face has 2 vertices"}},
      {"huge count", "ply\nformat binary_little_endian 1.0\nelement vertex 5000000000\nproperty float x\n"
                     "property float y\nproperty float z\nend_header\n\x01\x02",
       StatusCode::kInvalidArgument, {"too many vertices"}},
      {"count beyond body", "ply\nformat binary_little_endian 1.0\nelement vertex 100000\nproperty float x\n"
                            "property float y\nproperty float z\nend_header\n\x01\x02",
       StatusCode::kDataLoss, {"100000", "bytes follow the header"}},
  };
  for (const ErrorCase& c : cases) {
    auto r = ParsePly(c.data, "bad.ply");
    ASSERT_FALSE(r.ok()) << c.what;
    EXPECT_EQ(r.status().code(), c.code) << c.what << ": " << r.status().ToString();
    for (const std::string& part : c.message_parts) {
      EXPECT_THAT(r.status().message(), HasSubstr(part)) << c.what;
    }
  }
}

TEST(MeshIoErrors, TruncatedBinaryPlyNamesOffset) {
  auto good = EncodePly(RandomMesh(3, true, true, true), PlyFormat::kBinaryLittleEndian);
  ASSERT_TRUE(good.ok());
  auto r = ParsePly(good->substr(0, good->size() - 5), "cut.ply");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kDataLoss);
  EXPECT_THAT(r.status().message(), HasSubstr("cut.ply: face 79: truncated binary data"));
  EXPECT_THAT(r.status().message(), HasSubstr("offset"));
  auto extra = ParsePly(*good + "xx", "long.ply");
  ASSERT_FALSE(extra.ok());
  EXPECT_THAT(extra.status().message(), HasSubstr("2 unexpected bytes"));
}

TEST(MeshIoErrors, OffAndObjMessages) {
  const std::vector<ErrorCase> off_cases = {
      {"empty", "", StatusCode::kInvalidArgument, {"bad.off", "empty"}},
      {"4OFF", "4OFF\n", StatusCode::kInvalidArgument, {"unsupported OFF variant"}},
      {"binary", "OFF BINARY\n", StatusCode::kInvalidArgument, {"binary OFF"}},
      {"bad counts", "OFF\n3 x\n", StatusCode::kInvalidArgument, {"line 2", "bad header"}},
      {"non-numeric", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 one 0\n3 0 1 2\n", StatusCode::kInvalidArgument,
       {"bad.off", "line 5", "vertex 2", "'one'"}},
      {"wrong vertex values", "OFF\n1 0 0\n0 0\n", StatusCode::kInvalidArgument, {"line 3", "expected 3"}},
      {"index range", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n", StatusCode::kInvalidArgument,
       {"line 6", "face 0", "vertex index 7 out of range"}},
      {"wrong face count", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n5 0 1 2\n", StatusCode::kInvalidArgument,
       {"declares 5 vertices"}},
      {"truncated", "OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", StatusCode::kDataLoss,
       {"file ends", "expected 2 faces, found 1"}},
      {"extra", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0 1 2\n", StatusCode::kInvalidArgument,
       {"line 7", "after the last face"}},
      {"colour range", "COFF\n1 0 0\n0 0 0 300 0 0\n", StatusCode::kInvalidArgument, {"outside 0..255"}},
      {"huge counts", "OFF\n99999999 1 0\n", StatusCode::kDataLoss, {"do not fit"}},
  };
  for (const ErrorCase& c : off_cases) {
    auto r = ParseOff(c.data, "bad.off");
    ASSERT_FALSE(r.ok()) << c.what;
    EXPECT_EQ(r.status().code(), c.code) << c.what << ": " << r.status().ToString();
    for (const std::string& part : c.message_parts) EXPECT_THAT(r.status().message(), HasSubstr(part)) << c.what;
  }
  const std::vector<ErrorCase> obj_cases = {
      {"bad vertex", "v 0 0\n", StatusCode::kInvalidArgument, {"bad.obj", "line 1", "bad vertex"}},
      {"non-numeric", "v 0 0 0\nv 0 x 0\n", StatusCode::kInvalidArgument, {"line 2", "'x'"}},
      {"index range", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", StatusCode::kInvalidArgument,
       {"line 4", "vertex index 4 out of range"}},
      {"normal range", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1//1 2//1 3//1\n", StatusCode::kInvalidArgument,
       {"bad normal index"}},
      {"unknown", "v 0 0 0\nwibble 3\n", StatusCode::kInvalidArgument, {"line 2", "unknown statement 'wibble'"}},
      {"short face", "v 0 0 0\nv 1 0 0\nf 1 2\n", StatusCode::kInvalidArgument, {"face has 2 vertices"}},
  };
  for (const ErrorCase& c : obj_cases) {
    auto r = ParseObj(c.data, "bad.obj");
    ASSERT_FALSE(r.ok()) << c.what;
    EXPECT_EQ(r.status().code(), c.code) << c.what;
    for (const std::string& part : c.message_parts) EXPECT_THAT(r.status().message(), HasSubstr(part)) << c.what;
  }
}

// ---------------------------------------------------------------- robustness

using Parser = Result<TriangleMesh> (*)(std::string_view, std::string_view);

// Whatever comes back must be an error or a mesh that is safe to use.
void ExpectSafe(const Result<TriangleMesh>& r) {
  if (r.ok()) {
    EXPECT_TRUE(r->IsConsistent());
  } else {
    EXPECT_FALSE(r.status().message().empty());
  }
}

TEST(MeshIoFuzz, RandomBytesAreErrors) {
  std::mt19937_64 rng(2024);
  const std::pair<const char*, Parser> parsers[] = {{"ply", &ParsePly}, {"off", &ParseOff}, {"obj", &ParseObj}};
  int accepted = 0;
  for (const auto& [fmt, parse] : parsers) {
    for (int i = 0; i < 2000; ++i) {
      std::string buf(16 + rng() % 1024, '\0');
      for (char& c : buf) c = static_cast<char>(rng());
      auto r = parse(buf, "random");
      if (r.ok()) {
        // Only OBJ can accept noise: a buffer whose statements are all comments
        // ('#' before the first newline) is a valid, empty OBJ file.
        EXPECT_STREQ(fmt, "obj") << "buffer " << i;
        EXPECT_EQ(r->num_vertices(), 0u) << fmt << " buffer " << i;
        EXPECT_EQ(r->num_faces(), 0u) << fmt << " buffer " << i;
        ++accepted;
        continue;
      }
      EXPECT_THAT(r.status().message(), HasSubstr("random"));
    }
  }
  EXPECT_LT(accepted, 10);
}

TEST(MeshIoFuzz, RandomBytesBehindValidHeadersAreErrors) {
  std::mt19937_64 rng(77);
  const std::string ply_ascii =
      "ply\nformat ascii 1.0\nelement vertex 10\nproperty double x\nproperty double y\nproperty double z\n"
      "element face 5\nproperty list uchar int vertex_indices\nend_header\n";
  const std::string ply_bin =
      "ply\nformat binary_little_endian 1.0\nelement vertex 10\nproperty double x\nproperty double y\n"
      "property double z\nproperty short part\nelement face 5\nproperty list uchar int vertex_indices\nend_header\n";
  const std::string off = "OFF\n10 5 0\n";
  for (int i = 0; i < 3000; ++i) {
    std::string tail(rng() % 600, '\0');
    for (char& c : tail) c = static_cast<char>(rng());
    ExpectSafe(ParsePly(ply_ascii + tail, "x"));
    ExpectSafe(ParsePly(ply_bin + tail, "x"));
    ExpectSafe(ParseOff(off + tail, "x"));
  }
}

TEST(MeshIoFuzz, EveryTruncationOfBinaryPlyIsAnError) {
  auto good = EncodePly(RandomMesh(8, true, true, true, 20, 30), PlyFormat::kBinaryLittleEndian);
  ASSERT_TRUE(good.ok());
  for (size_t n = 0; n < good->size(); ++n) {
    auto r = ParsePly(std::string_view(*good).substr(0, n), "cut.ply");
    ASSERT_FALSE(r.ok()) << "prefix of " << n << " bytes parsed";
  }
}

TEST(MeshIoFuzz, TruncationsOfTextFilesAreSafe) {
  const TriangleMesh m = RandomMesh(9, true, true, true, 15, 20);
  const std::string ascii = *EncodePly(m, PlyFormat::kAscii);
  const std::string off = *EncodeOff(m);
  const std::string obj = *EncodeObj(m);
  for (size_t n = 0; n < ascii.size(); ++n) {
    auto r = ParsePly(std::string_view(ascii).substr(0, n), "cut.ply");
    // Cutting inside the last number can leave a shorter valid number; anything
    // that loses a whole line must fail.
    if (n < ascii.rfind('\n', ascii.size() - 2)) {
      ASSERT_FALSE(r.ok()) << n;
    }
    ExpectSafe(r);
  }
  for (size_t n = 0; n < off.size(); ++n) {
    auto r = ParseOff(std::string_view(off).substr(0, n), "cut.off");
    if (n < off.rfind('\n', off.size() - 2)) {
      ASSERT_FALSE(r.ok()) << n;
    }
    ExpectSafe(r);
  }
  for (size_t n = 0; n < obj.size(); ++n) ExpectSafe(ParseObj(std::string_view(obj).substr(0, n), "cut.obj"));
}

TEST(MeshIoFuzz, MutatedFilesAreSafe) {
  std::mt19937_64 rng(4242);
  const TriangleMesh m = RandomMesh(11, true, true, true, 12, 16);
  const std::string inputs[] = {*EncodePly(m, PlyFormat::kBinaryLittleEndian), *EncodePly(m, PlyFormat::kAscii),
                                *EncodeOff(m), *EncodeObj(m)};
  const Parser parsers[] = {&ParsePly, &ParsePly, &ParseOff, &ParseObj};
  for (int k = 0; k < 4; ++k) {
    for (int i = 0; i < 1500; ++i) {
      std::string s = inputs[k];
      const int edits = 1 + static_cast<int>(rng() % 4);
      for (int e = 0; e < edits; ++e) {
        const size_t at = rng() % s.size();
        switch (rng() % 4) {
          case 0: s[at] = static_cast<char>(rng()); break;                       // byte
          case 1: s[at] = static_cast<char>(s[at] ^ (1 << (rng() % 8))); break;  // bit
          case 2: s.erase(at, 1 + rng() % 8); break;
          default: s.insert(at, 1 + rng() % 4, "0123456789 \n-."[rng() % 14]); break;
        }
        if (s.empty()) s = "x";
      }
      ExpectSafe(parsers[k](s, "mutated"));
    }
  }
}

// ---------------------------------------------------------------- reference data

TEST(MeshIoData, DinoSparseReferenceHull) {
  // The dataset README lists model.off (a reference visual hull with two closed
  // components), but the file is not shipped in ../shared/data right now; the
  // acceptance figures are checked whenever it is present.
  const std::string path = std::string(HULLCAST_SOURCE_DIR) + "/../shared/data/dino-sparse/model.off";
  if (!std::filesystem::exists(path)) {
    GTEST_SKIP() << "model.off is not in ../shared/data/dino-sparse (listed in its README but not shipped)";
  }
  auto m = ReadMesh(path);
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  const TopologyReport r = AnalyzeTopology(*m);
  EXPECT_EQ(m->num_vertices(), 3890u);
  EXPECT_EQ(m->num_faces(), 7772u);
  EXPECT_TRUE(r.closed) << r.ToString();
  EXPECT_TRUE(r.manifold) << r.ToString();
  EXPECT_EQ(r.components, 2u) << r.ToString();
}

}  // namespace
}  // namespace hullcast
