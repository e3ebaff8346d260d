// The medial graph (§2.4.1): a k-nearest-neighbour graph on the interior
// points, standing in for the medial axis, and the *surface ring* of each
// node: the surface vertices inside a ball slightly larger than its distance
// to the surface (the approximate points of contact of its medial ball).
//
// Interior points that fall within one cell of a grid (about an edge length)
// are merged into one node first: a cylinder's vertices all map onto its axis,
// and without merging a k-NN graph links only points of the same cross-section
// and falls apart along the axis. Mesh edges also link the nodes of their two
// vertices, so a connected surface always gives a connected graph.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "core/mesh.h"
#include "core/status.h"
#include "tracking/interior_points.h"
#include "tracking/mesh_graph.h"
#include "tracking/point_index.h"

namespace hullcast::tracking {

struct MedialGraphOptions {
  int k = 6;                       // nearest neighbours per node
  double cluster_cell_edges = 1.0; // merge cell size, in average edge lengths
  double ring_scale = 1.15;        // ring radius = ring_scale × distance to surface + margin
  double ring_margin_edges = 0.5;  // margin in average edge lengths (keeps rings non-empty on coarse meshes)
  Status Validate() const;
};

struct MedialGraph {
  std::vector<Eigen::Vector3d> nodes;
  std::vector<double> radius;                    // distance to the nearest surface vertex
  std::vector<std::vector<uint32_t>> rings;      // surface vertex ids of each node's ring
  std::vector<uint32_t> node_of_vertex;          // the node each surface vertex's interior point joined
  std::vector<uint32_t> offsets, targets;        // adjacency (compressed rows), symmetric
  std::vector<double> lengths;                   // Euclidean edge lengths, parallel to targets

  size_t num_nodes() const { return nodes.size(); }
};

MedialGraph BuildMedialGraph(const VertexGraph& vertex_graph,
                             const InteriorPoints& interior, const PointIndex& surface_index,
                             double edge_length, const MedialGraphOptions& options);

}  // namespace hullcast::tracking
