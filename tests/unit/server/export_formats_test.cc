// Export of recorded frames (issue 6): PLY/OBJ read back with core/mesh_io,
// GLB checked structurally (header, chunk lengths, accessor counts, the
// binary positions equal to the mesh's).
#include <cstring>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "core/mesh_io.h"
#include "server/export.h"
#include "server/recording_format.h"
#include "synthetic_mesh.h"

namespace hullcast::server {
namespace {
namespace fs = std::filesystem;

template <typename T>
T At(const std::string& b, size_t off) {
  T v;
  std::memcpy(&v, b.data() + off, sizeof(T));
  return v;
}

TEST(ExportFormats, GlbStructure) {
  const auto mesh = testing::SyntheticBody(3, 10, 12);
  const std::string glb = EncodeGlb(mesh);
  ASSERT_GE(glb.size(), 28u);
  EXPECT_EQ(At<uint32_t>(glb, 0), 0x46546C67u);
  EXPECT_EQ(At<uint32_t>(glb, 4), 2u);
  EXPECT_EQ(At<uint32_t>(glb, 8), glb.size());
  const uint32_t json_len = At<uint32_t>(glb, 12);
  EXPECT_EQ(json_len % 4, 0u);
  EXPECT_EQ(At<uint32_t>(glb, 16), 0x4E4F534Au);
  const std::string json = glb.substr(20, json_len);
  EXPECT_NE(json.find("\"COLOR_0\":2"), std::string::npos);
  EXPECT_NE(json.find("\"count\":" + std::to_string(mesh.num_faces() * 3)), std::string::npos);
  const size_t bin_off = 20 + json_len;
  const uint32_t bin_len = At<uint32_t>(glb, bin_off);
  EXPECT_EQ(At<uint32_t>(glb, bin_off + 4), 0x004E4942u);
  EXPECT_EQ(bin_len, mesh.num_vertices() * 12 + mesh.num_faces() * 12 + mesh.num_vertices() * 12);
  EXPECT_EQ(bin_off + 8 + bin_len, glb.size());
  for (size_t v = 0; v < mesh.num_vertices(); v += 17)
    for (int k = 0; k < 3; ++k)
      EXPECT_FLOAT_EQ(At<float>(glb, bin_off + 8 + v * 12 + k * 4), static_cast<float>(mesh.positions[v][k]));
  const size_t idx = bin_off + 8 + mesh.num_vertices() * 12;
  EXPECT_EQ(At<uint32_t>(glb, idx + 12 * 5 + 4), mesh.faces[5][1].value);
  // An empty mesh is still a valid file.
  const std::string empty = EncodeGlb(TriangleMesh{});
  EXPECT_EQ(At<uint32_t>(empty, 8), empty.size());
}

TEST(ExportFormats, RecordingFramesToPlyObjGlb) {
  const fs::path root = fs::temp_directory_path() / ("hullcast_export_" + std::to_string(::getpid()));
  fs::remove_all(root);
  const std::string rec = (root / "rec").string();
  std::vector<TriangleMesh> meshes;
  {
    auto w = RecordWriter::Create(rec);
    ASSERT_TRUE(w.ok());
    for (int i = 0; i < 6; ++i) {
      meshes.push_back(testing::SyntheticBody(i, 10, 12));
      const auto f = testing::SyntheticMeshFrame(10 + i, 1000 + i, meshes.back());
      ASSERT_TRUE(w->Append("mesh", 10 + i, 1000 + i, f.SerializeAsString()).ok());
      ASSERT_TRUE(w->Append("health.cam0", 0, 1000 + i, "not a mesh").ok());
    }
    ASSERT_TRUE(w->Append("mesh", 99, 2000, "\xff\xff garbage").ok());  // counted as failed, skipped
    ASSERT_TRUE(w->Close().ok());
  }
  for (const char* fmt : {"ply", "obj", "glb"}) {
    ExportOptions o;
    o.recording_dir = rec;
    o.out_dir = (root / fmt).string();
    o.format = ParseExportFormat(fmt).value();
    o.first_frame = 11;
    o.last_frame = 13;
    auto s = ExportRecording(o);
    ASSERT_TRUE(s.ok()) << s.status().ToString();
    EXPECT_EQ(s->exported, 3u) << fmt;
    EXPECT_EQ(s->failed, 0u);
    ASSERT_EQ(s->files.size(), 3u);
    EXPECT_EQ(fs::path(s->files[0]).filename().string(), std::string("frame-11.") + fmt);
    if (std::string(fmt) != "glb") {
      auto m = ReadMesh(s->files[1]);
      ASSERT_TRUE(m.ok()) << m.status().ToString();
      EXPECT_EQ(m->num_vertices(), meshes[2].num_vertices());
      EXPECT_EQ(m->num_faces(), meshes[2].num_faces());
      EXPECT_NEAR(m->positions[7].x(), meshes[2].positions[7].x(), 1e-5);
    } else {
      EXPECT_GT(fs::file_size(s->files[2]), 1000u);
    }
  }
  ExportOptions all;
  all.recording_dir = rec;
  all.out_dir = (root / "all").string();
  auto s = ExportRecording(all);
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(s->exported, 6u);
  EXPECT_EQ(s->failed, 1u);
  EXPECT_FALSE(ParseExportFormat("stl").ok());
  fs::remove_all(root);
}

}  // namespace
}  // namespace hullcast::server
