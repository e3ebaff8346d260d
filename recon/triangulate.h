// Triangulation of a planar polygon with holes without new vertices (ear
// clipping after bridging each hole to the outer boundary; Eberly,
// "Triangulation by Ear Clipping", 2002). EPVH faces are non-convex and may have
// holes; keeping exactly the face's boundary vertices makes neighbouring faces'
// triangulations meet edge to edge, so the hull mesh stays closed.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace hullcast::recon {

struct TriangulationStats {
  size_t forced_ears = 0;  // steps where no valid ear existed (degenerate input); a triangle was cut anyway
};

// `rings[0]` is the outer boundary (positive signed area), the others are holes
// inside it (negative area). Vertex indices of the output refer to the rings
// concatenated in order. Output triangles are counter-clockwise (positive).
// Always terminates; returns n - 2 + 2 * holes triangles for n vertices
// unless degenerate triangles had to be dropped.
std::vector<std::array<int, 3>> TriangulatePolygon(const std::vector<std::vector<Eigen::Vector2d>>& rings,
                                                   TriangulationStats* stats = nullptr);

// Working memory of TriangulateRings, reused between calls (one per thread):
// no allocation per polygon once warm.
struct TriangulationScratch {
  std::vector<int> poly, bridged, prev, next, holes;
  std::vector<double> hole_max_x;
  std::vector<uint8_t> convex;
};

// The same triangulation on rings stored back to back: ring r is
// pts[ring_start[r] .. ring_start[r + 1]), ring 0 the outer boundary. Appends
// the triangles (indices into pts) to `tris`. A single strictly convex ring is
// fanned without ear tests (the triangles ear clipping would cut, in the same
// order).
void TriangulateRings(const Eigen::Vector2d* pts, const uint32_t* ring_start, size_t rings,
                      TriangulationScratch& scratch, std::vector<std::array<int, 3>>& tris,
                      TriangulationStats* stats = nullptr);

}  // namespace hullcast::recon
