// Vertex adjacency of a triangle mesh (compressed rows), connected components
// and Dijkstra distances along edges: the graph on which geodesic eccentricity
// (§2.5.2, §4.4.1) and the label clean-up of the segmentation run.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "core/mesh.h"

namespace hullcast::tracking {

struct VertexGraph {
  std::vector<uint32_t> offsets;  // size V+1
  std::vector<uint32_t> targets;  // neighbours of v: targets[offsets[v] .. offsets[v+1])
  std::vector<double> lengths;    // Euclidean edge lengths, parallel to targets

  size_t num_vertices() const { return offsets.empty() ? 0 : offsets.size() - 1; }
  size_t degree(uint32_t v) const { return offsets[v + 1] - offsets[v]; }
};

// Unique undirected edges of the valid, non-degenerate faces.
VertexGraph BuildVertexGraph(const TriangleMesh& mesh);

// Component index per vertex (0..count-1); isolated vertices are their own component.
std::vector<uint32_t> ConnectedComponents(const VertexGraph& graph, uint32_t* count);

// Shortest-path distances from `sources` (distance 0) along the graph's edges;
// +infinity where unreachable.
std::vector<double> Dijkstra(const VertexGraph& graph, const std::vector<uint32_t>& sources);

}  // namespace hullcast::tracking
