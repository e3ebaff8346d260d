// Mesh simplification to a target edge length (§2.5.1: the thesis simplifies
// with CGAL before segmenting, and sets ε = 3 × the average edge length of the
// simplified mesh). The interior points need not be as dense as the
// reconstruction's vertices. Two forms:
//  - SimplifyToEdgeLength: edge collapse only (shortest first). Enough for a
//    mesh whose triangles are already well shaped.
//  - RemeshToEdgeLength: isotropic remeshing (Botsch & Kobbelt 2004, "A
//    remeshing approach to multiresolution modeling"): split long edges,
//    collapse short ones, flip edges towards valence 6, tangential smoothing.
//    EPVH hulls are made of long thin triangles (cone-face strips between
//    viewing edges, tens of centimetres long and millimetres wide); collapsing
//    alone leaves them long, so the later steps would see vertices only along
//    the contour generators and rings with holes the size of a limb.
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
  size_t splits = 0, flips = 0;  // RemeshToEdgeLength only
  size_t locked_vertices = 0;  // on a boundary or non-manifold edge/fan: never moved
  double average_edge_length = 0.0;
};

// Collapses the shortest edges first (midpoint placement) while they are
// shorter than the target, checking the link condition so the mesh stays
// manifold. Vertices on boundary or non-manifold edges and non-manifold fans
// are locked: the simplification never changes the topology of its input.
Result<SimplifiedMesh> SimplifyToEdgeLength(const TriangleMesh& input, const SimplifyOptions& options);

struct RemeshOptions {
  // Target edge length L (metres, > 0).
  double target_edge_length = 0.0;
  // Split above split_factor × L, collapse below collapse_factor × L (and
  // never create an edge above split_factor × L by a collapse). Botsch &
  // Kobbelt use 4/3 and 4/5, which converge to lengths close to L but churn:
  // on EPVH slivers each split of a long edge lands next to the split of its
  // parallel neighbour and is collapsed again. 2 and 0.7 take about half the
  // operations and still give well-shaped triangles (5th percentile of the
  // smallest angle ≈ 15–25° on EPVH hulls against < 1° in the input).
  double split_factor = 2.0;
  double collapse_factor = 0.7;
  // First, edges below crowd_factor × L are collapsed guarded against
  // fold-overs only (not against long edges): EPVH vertices crowd along the
  // contour generators, and their slivers' far ends would refuse every
  // guarded collapse. Kept below collapse_factor so a well-shaped input is
  // not coarsened past the target by this unguarded pass.
  double crowd_factor = 0.6;
  // Split / collapse / flip / smooth rounds after the first collapse of the
  // crowded input vertices. The result only feeds a segmentation (ε ≈ 3 L),
  // so rounds beyond two buy nothing there.
  int iterations = 2;
  // Tangential relaxation step towards the neighbours' centroid (0 = none).
  double smoothing = 0.5;
  // Collapse and flip guards: a face normal may turn by at most
  // acos(min_normal_cosine), and an edge is flipped only when its two faces
  // are nearly coplanar (unit normals' dot >= flip_coplanar_cosine), so a
  // flip never cuts across a crease of the hull.
  double min_normal_cosine = 0.3;
  double flip_coplanar_cosine = 0.9;
  Status Validate() const;
};

// Isotropic remeshing to edges of about `target_edge_length`. Same guarantees
// as SimplifyToEdgeLength: vertices on boundary or non-manifold edges and
// fans are locked (never moved or removed, their irregular edges never
// split), the link condition keeps a closed manifold closed and manifold, and
// `vertex_of_input` maps each input vertex to the output vertex it was
// merged into (vertices move by at most a fraction of L in smoothing).
Result<SimplifiedMesh> RemeshToEdgeLength(const TriangleMesh& input, const RemeshOptions& options);

}  // namespace hullcast::tracking
