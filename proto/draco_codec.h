// Draco mesh compression for MeshFrame (GEOMETRY_ENCODING_DRACO; DESIGN.md §4
// "mesh compression on the wire"). Positions are quantized (Draco's uniform
// grid over the bounding box), colours kept at 8 bits.
//
// Vertex order matters here: TrackFrame refers to mesh vertices by index
// (vertex_segments, track points), so by default the sequential Draco coder
// is used, which keeps vertex and face order. Edgebreaker compresses better
// (about 2x on connectivity) but renumbers vertices; choose it only for
// consumers that do not correlate vertex ids (preserve_order = false).
#pragma once

#include <string>
#include <string_view>

#include "core/mesh.h"
#include "core/status.h"
#include "proto/messages.h"

namespace hullcast::proto {

struct DracoOptions {
  // Position quantization bits over the mesh's bounding box (Draco's
  // recommended 11–14): 14 bits on a 3 m room is 0.18 mm.
  int position_bits = 14;
  // Encoder speed 0 (best compression) .. 10 (fastest); decode speed equal.
  int speed = 7;
  // Sequential coder (keeps vertex/face order) instead of Edgebreaker.
  bool preserve_order = true;
  Status Validate() const;
};

// Encodes positions, faces and (when one per vertex) colours.
// InvalidArgument for an inconsistent mesh (face index out of range) or
// invalid options; Internal when Draco refuses.
Result<std::string> EncodeDraco(const TriangleMesh& mesh, const DracoOptions& options = {});
// Decodes a Draco mesh; DataLoss on a payload Draco cannot decode or that
// decodes to an inconsistent mesh. Never aborts on bad input as far as
// Draco's own checks go (fuzzed in tests/unit/proto/draco_codec_test.cc).
Result<TriangleMesh> DecodeDraco(std::string_view bytes);

// RAW → DRACO in place (no-op when already DRACO).
Status CompressMeshFrame(v1::MeshFrame* frame, const DracoOptions& options = {});
// DRACO → RAW in place (no-op when already RAW).
Status DecompressMeshFrame(v1::MeshFrame* frame);

}  // namespace hullcast::proto
