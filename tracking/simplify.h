// Mesh simplification to a target edge length by edge collapse (§2.5.1: the
// thesis simplifies with CGAL before segmenting, and sets ε = 3 × the average
// edge length of the simplified mesh). The interior points need not be as dense
// as the reconstruction's vertices, and EPVH hulls have many slivers, so
// collapsing short edges both speeds up and regularises the later steps.
#pragma once

#include <cstdint>
#include <vector>

#include "core/ids.h"
#include "core/mesh.h"
#include "core/status.h"

namespace hullcast::tracking {

struct SimplifyOptions {
  // Edges shorter than this are collapsed (metres, > 0). The average edge
  // length of the result lands between about 1× and 1.4× this value.
  double target_edge_length = 0.0;
  // A collapse is refused when it would create an edge longer than this many
  // target lengths (keeps triangles from stretching across a thin part).
  double max_edge_factor = 1.7;
  // A collapse is refused when a surrounding face's normal would turn by more
  // than acos(min_normal_cosine) (prevents fold-overs).
  double min_normal_cosine = 0.3;
  Status Validate() const;
};

struct SimplifiedMesh {
  TriangleMesh mesh;  // positions and faces only; closed manifold input stays closed manifold
  // For every input vertex the output vertex it was merged into; invalid for
  // input vertices that no valid face references.
  std::vector<VertexId> vertex_of_input;
  size_t collapses = 0;
  size_t locked_vertices = 0;  // on a boundary or non-manifold edge/fan: never moved
  double average_edge_length = 0.0;
};

// Collapses the shortest edges first (midpoint placement) while they are
// shorter than the target, checking the link condition so the mesh stays
// manifold. Vertices on boundary or non-manifold edges and non-manifold fans
// are locked: the simplification never changes the topology of its input.
Result<SimplifiedMesh> SimplifyToEdgeLength(const TriangleMesh& input, const SimplifyOptions& options);

}  // namespace hullcast::tracking
