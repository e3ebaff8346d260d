// Draco mesh compression for the wire (issue 4: "Draco encoding for the
// wire"): MeshFrames carry the hull as a Draco buffer, positions quantised,
// optional per-vertex colours. Connectivity is kept (Edgebreaker), vertex order
// is not: Draco renumbers vertices.
#pragma once

#include <string>
#include <string_view>

#include "core/mesh.h"
#include "core/status.h"

namespace hullcast::recon {

struct DracoOptions {
  int position_bits = 14;  // quantisation of positions over the bounding box
  int colour_bits = 8;
  int speed = 5;           // 0 = best compression, 10 = fastest (Draco's scale)

  Status Validate() const;
};

Result<std::string> EncodeDraco(const TriangleMesh& mesh, const DracoOptions& options = {});
Result<TriangleMesh> DecodeDraco(std::string_view data);

}  // namespace hullcast::recon
