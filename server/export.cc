#include "server/export.h"

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "core/log.h"
#include "core/mesh_io.h"
#include "proto/convert.h"
#include "proto/messages.h"
#include "server/recording_format.h"

namespace hullcast::server {
namespace fs = std::filesystem;

Result<ExportFormat> ParseExportFormat(const std::string& name) {
  if (name == "ply") return ExportFormat::kPly;
  if (name == "obj") return ExportFormat::kObj;
  if (name == "glb") return ExportFormat::kGlb;
  return InvalidArgumentError("unknown export format '" + name + "' (ply, obj or glb)");
}

const char* ExportExtension(ExportFormat f) {
  switch (f) {
    case ExportFormat::kPly: return "ply";
    case ExportFormat::kObj: return "obj";
    case ExportFormat::kGlb: return "glb";
  }
  return "bin";
}

namespace {
template <typename T>
void Put(std::string& b, T v) {
  b.append(reinterpret_cast<const char*>(&v), sizeof(T));
}
float SrgbToLinear(uint8_t c) {
  const float s = c / 255.0f;
  return s <= 0.04045f ? s / 12.92f : std::pow((s + 0.055f) / 1.055f, 2.4f);
}
}  // namespace

std::string EncodeGlb(const TriangleMesh& mesh) {
  // Binary buffer: positions | indices | colours, each 4-byte aligned (all
  // elements are 4-byte scalars, so no padding is needed between them).
  std::string bin;
  const size_t nv = mesh.num_vertices(), nf = mesh.num_faces();
  float mn[3] = {0, 0, 0}, mx[3] = {0, 0, 0};
  for (size_t i = 0; i < nv; ++i)
    for (int k = 0; k < 3; ++k) {
      const float v = static_cast<float>(mesh.positions[i][k]);
      Put(bin, v);
      if (i == 0 || v < mn[k]) mn[k] = v;
      if (i == 0 || v > mx[k]) mx[k] = v;
    }
  const size_t pos_bytes = bin.size();
  for (const auto& f : mesh.faces)
    for (int k = 0; k < 3; ++k) Put(bin, static_cast<uint32_t>(f[k].value));
  const size_t idx_bytes = bin.size() - pos_bytes;
  const bool colors = mesh.has_colors() && mesh.colors.size() == nv;
  if (colors)
    for (const auto& c : mesh.colors)
      for (int k = 0; k < 3; ++k) Put(bin, SrgbToLinear(c[k]));
  const size_t col_bytes = bin.size() - pos_bytes - idx_bytes;

  std::ostringstream j;
  j.precision(9);
  j << R"({"asset":{"version":"2.0","generator":"hullcast export"},"scene":0,"scenes":[{"nodes":[0]}],)"
    << R"("nodes":[{"mesh":0}],)";
  if (nv == 0 || nf == 0) {
    j << R"("meshes":[{"primitives":[]}]})";
  } else {
    j << R"("buffers":[{"byteLength":)" << bin.size() << "}],";
    j << R"("bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":)" << pos_bytes << R"(,"target":34962},)"
      << R"({"buffer":0,"byteOffset":)" << pos_bytes << R"(,"byteLength":)" << idx_bytes << R"(,"target":34963})";
    if (colors)
      j << R"(,{"buffer":0,"byteOffset":)" << pos_bytes + idx_bytes << R"(,"byteLength":)" << col_bytes
        << R"(,"target":34962})";
    j << "],";
    j << R"("accessors":[{"bufferView":0,"componentType":5126,"count":)" << nv << R"(,"type":"VEC3","min":[)" << mn[0]
      << "," << mn[1] << "," << mn[2] << R"(],"max":[)" << mx[0] << "," << mx[1] << "," << mx[2] << "]},"
      << R"({"bufferView":1,"componentType":5125,"count":)" << nf * 3 << R"(,"type":"SCALAR"})";
    if (colors) j << R"(,{"bufferView":2,"componentType":5126,"count":)" << nv << R"(,"type":"VEC3"})";
    j << "],";
    j << R"("meshes":[{"primitives":[{"attributes":{"POSITION":0)" << (colors ? R"(,"COLOR_0":2)" : "")
      << R"(},"indices":1,"mode":4}]}]})";
  }
  std::string json = j.str();
  while (json.size() % 4) json.push_back(' ');  // JSON chunk padded with spaces (glTF 2.0 §4.4.3)
  while (bin.size() % 4) bin.push_back('\0');
  std::string out;
  const bool has_bin = !(nv == 0 || nf == 0);
  const uint32_t total = 12 + 8 + static_cast<uint32_t>(json.size()) + (has_bin ? 8 + static_cast<uint32_t>(bin.size()) : 0);
  Put(out, uint32_t{0x46546C67});  // "glTF"
  Put(out, uint32_t{2});
  Put(out, total);
  Put(out, static_cast<uint32_t>(json.size()));
  Put(out, uint32_t{0x4E4F534A});  // "JSON"
  out += json;
  if (has_bin) {
    Put(out, static_cast<uint32_t>(bin.size()));
    Put(out, uint32_t{0x004E4942});  // "BIN\0"
    out += bin;
  }
  return out;
}

Status WriteGlb(const std::string& path, const TriangleMesh& mesh) {
  const std::string bytes = EncodeGlb(mesh);
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  if (!f) return IoError("cannot create " + path);
  f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!f) return IoError("write failed: " + path);
  return Status::Ok();
}

Status ExportOptions::Validate() const {
  if (recording_dir.empty()) return InvalidArgumentError("export: recording_dir is empty");
  if (out_dir.empty()) return InvalidArgumentError("export: out_dir is empty");
  if (last_frame < first_frame) return InvalidArgumentError("export: last frame before first frame");
  return Status::Ok();
}

Result<ExportSummary> ExportRecording(const ExportOptions& o) {
  HC_RETURN_IF_ERROR(o.Validate());
  HC_ASSIGN_OR_RETURN(RecordingReader reader, RecordingReader::Open(o.recording_dir));
  std::error_code ec;
  fs::create_directories(o.out_dir, ec);
  if (ec) return IoError("cannot create " + o.out_dir + ": " + ec.message());
  ExportSummary summary;
  auto log = Log("server");
  for (size_t i = 0; i < reader.size(); ++i) {
    const auto& e = reader.entries()[i];
    if (e.topic().rfind("mesh", 0) != 0 || e.frame_id() < o.first_frame || e.frame_id() > o.last_frame) continue;
    auto fail = [&](const Status& s) {
      ++summary.failed;
      log->warn("export: record {} (frame {}): {}", i, e.frame_id(), s.ToString());
    };
    Result<Record> rec = reader.Read(i);
    if (!rec.ok()) { fail(rec.status()); continue; }
    auto frame = proto::ParseMessage<proto::v1::MeshFrame>(rec->payload);
    if (!frame.ok()) { fail(frame.status()); continue; }
    if (Status v = proto::Validate(*frame); !v.ok()) { fail(v); continue; }
    auto mesh = proto::MeshFromProto(*frame);
    if (!mesh.ok()) { fail(mesh.status()); continue; }
    const std::string path =
        (fs::path(o.out_dir) / ("frame-" + std::to_string(e.frame_id()) + "." + ExportExtension(o.format))).string();
    Status w = o.format == ExportFormat::kPly   ? WritePly(path, *mesh)
               : o.format == ExportFormat::kObj ? WriteObj(path, *mesh)
                                                : WriteGlb(path, *mesh);
    if (!w.ok()) return w;  // output trouble (disk full) ends the export
    ++summary.exported;
    summary.files.push_back(path);
  }
  return summary;
}

}  // namespace hullcast::server
