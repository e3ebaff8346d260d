#include "tracking/medial_graph.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>
#include <utility>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace hullcast::tracking {

Status MedialGraphOptions::Validate() const {
  if (k < 1 || k > 64) return InvalidArgumentError("medial graph: k must be in [1, 64]");
  if (!(cluster_cell_edges >= 0.0)) return InvalidArgumentError("medial graph: cluster_cell_edges must be >= 0");
  if (!(ring_scale >= 1.0)) return InvalidArgumentError("medial graph: ring_scale must be >= 1");
  if (!(ring_margin_edges >= 0.0)) return InvalidArgumentError("medial graph: ring_margin_edges must be >= 0");
  return Status::Ok();
}

namespace {

struct CellKey {
  int64_t x, y, z;
  bool operator==(const CellKey&) const = default;
};
struct CellHash {
  size_t operator()(const CellKey& k) const {
    return static_cast<size_t>(k.x * 73856093LL ^ k.y * 19349663LL ^ k.z * 83492791LL);
  }
};

}  // namespace

MedialGraph BuildMedialGraph(const VertexGraph& vertex_graph,
                             const InteriorPoints& interior, const PointIndex& surface_index,
                             double edge_length, const MedialGraphOptions& options) {
  MedialGraph g;
  const size_t nv = interior.points.size();
  g.node_of_vertex.assign(nv, 0);

  // 1. Merge interior points per grid cell.
  const double cell = options.cluster_cell_edges * edge_length;
  std::vector<Eigen::Vector3d> sums;
  std::vector<uint32_t> counts;
  if (cell > 0.0) {
    std::unordered_map<CellKey, uint32_t, CellHash> cells;
    cells.reserve(nv);
    for (size_t v = 0; v < nv; ++v) {
      const Eigen::Vector3d& p = interior.points[v];
      const CellKey key{static_cast<int64_t>(std::floor(p.x() / cell)), static_cast<int64_t>(std::floor(p.y() / cell)),
                        static_cast<int64_t>(std::floor(p.z() / cell))};
      auto [it, inserted] = cells.emplace(key, static_cast<uint32_t>(sums.size()));
      if (inserted) {
        sums.push_back(Eigen::Vector3d::Zero());
        counts.push_back(0);
      }
      sums[it->second] += p;
      ++counts[it->second];
      g.node_of_vertex[v] = it->second;
    }
  } else {
    for (size_t v = 0; v < nv; ++v) {
      g.node_of_vertex[v] = static_cast<uint32_t>(v);
      sums.push_back(interior.points[v]);
      counts.push_back(1);
    }
  }
  const size_t n = sums.size();
  g.nodes.resize(n);
  for (size_t i = 0; i < n; ++i) g.nodes[i] = sums[i] / static_cast<double>(counts[i]);

  // 2. Radius (distance to the surface) and surface ring of every node.
  g.radius.resize(n);
  g.rings.resize(n);
  const double margin = options.ring_margin_edges * edge_length;
  // Nodes are independent (each writes only its own radius and ring, and the
  // kd-tree queries are thread-safe): blocks of them on oneTBB workers.
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 64), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t i = r.begin(); i < r.end(); ++i) {
      double d2 = 0.0;
      surface_index.Nearest(g.nodes[i], &d2);
      g.radius[i] = std::sqrt(d2);
      surface_index.Radius(g.nodes[i], options.ring_scale * g.radius[i] + margin, g.rings[i]);
    }
  });

  // 3. Edges: k nearest nodes plus the nodes of mesh-adjacent vertices.
  std::vector<std::pair<uint32_t, uint32_t>> edges;
  edges.reserve(n * static_cast<size_t>(options.k) * 2 + vertex_graph.targets.size());
  {
    PointIndex node_index(g.nodes);
    std::vector<uint32_t> idx;
    std::vector<double> d2;
    for (uint32_t i = 0; i < n; ++i) {
      node_index.Knn(g.nodes[i], static_cast<size_t>(options.k) + 1, idx, d2);
      for (uint32_t j : idx) {
        if (j == i) continue;
        edges.emplace_back(i, j);
        edges.emplace_back(j, i);
      }
    }
  }
  for (uint32_t v = 0; v + 1 < vertex_graph.offsets.size(); ++v) {
    for (uint32_t e = vertex_graph.offsets[v]; e < vertex_graph.offsets[v + 1]; ++e) {
      const uint32_t a = g.node_of_vertex[v], b = g.node_of_vertex[vertex_graph.targets[e]];
      if (a != b) edges.emplace_back(a, b);  // both directions appear: the vertex graph is symmetric
    }
  }
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  g.offsets.assign(n + 1, 0);
  for (const auto& e : edges) ++g.offsets[e.first + 1];
  for (size_t i = 0; i < n; ++i) g.offsets[i + 1] += g.offsets[i];
  g.targets.resize(edges.size());
  g.lengths.resize(edges.size());
  for (size_t i = 0; i < edges.size(); ++i) {
    g.targets[i] = edges[i].second;
    g.lengths[i] = (g.nodes[edges[i].first] - g.nodes[edges[i].second]).norm();
  }
  return g;
}

}  // namespace hullcast::tracking
