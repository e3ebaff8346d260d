// Export of recorded mesh frames (issue 6): PLY and OBJ through core/mesh_io,
// glTF 2.0 binary (GLB) written here: one mesh with POSITION (float VEC3,
// with the min/max the spec requires), uint32 indices and, when the mesh has
// colours, COLOR_0 (float VEC3, linear: glTF colours are linear, ours sRGB).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/mesh.h"
#include "core/status.h"

namespace hullcast::server {

enum class ExportFormat { kPly, kObj, kGlb };
Result<ExportFormat> ParseExportFormat(const std::string& name);  // "ply" | "obj" | "glb"
const char* ExportExtension(ExportFormat f);

// The GLB file bytes of `mesh` (empty meshes allowed: no primitive data).
std::string EncodeGlb(const TriangleMesh& mesh);
Status WriteGlb(const std::string& path, const TriangleMesh& mesh);

struct ExportOptions {
  std::string recording_dir;
  std::string out_dir;  // created when missing
  ExportFormat format = ExportFormat::kPly;
  // Frame ids [first_frame, last_frame], inclusive.
  uint64_t first_frame = 0;
  uint64_t last_frame = UINT64_MAX;
  Status Validate() const;
};

struct ExportSummary {
  uint64_t exported = 0;
  uint64_t failed = 0;  // records that did not read, parse, validate or decode (skipped, warned)
  std::vector<std::string> files;
};

// Writes frame-<id>.<ext> for every mesh record (topic "mesh*") in range.
Result<ExportSummary> ExportRecording(const ExportOptions& options);

}  // namespace hullcast::server
