#include "tracking/mesh_graph.h"

#include <algorithm>
#include <limits>
#include <queue>
#include <utility>

namespace hullcast::tracking {

VertexGraph BuildVertexGraph(const TriangleMesh& mesh) {
  const size_t n = mesh.num_vertices();
  std::vector<std::pair<uint32_t, uint32_t>> edges;
  edges.reserve(mesh.num_faces() * 6);
  for (const Triangle& t : mesh.faces) {
    if (t[0].value >= n || t[1].value >= n || t[2].value >= n) continue;
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) continue;
    for (int i = 0; i < 3; ++i) {
      const uint32_t a = t[i].value, b = t[(i + 1) % 3].value;
      edges.emplace_back(a, b);
      edges.emplace_back(b, a);
    }
  }
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  VertexGraph g;
  g.offsets.assign(n + 1, 0);
  for (const auto& e : edges) ++g.offsets[e.first + 1];
  for (size_t i = 0; i < n; ++i) g.offsets[i + 1] += g.offsets[i];
  g.targets.resize(edges.size());
  g.lengths.resize(edges.size());
  for (size_t i = 0; i < edges.size(); ++i) {  // edges are sorted by source: rows fill in order
    g.targets[i] = edges[i].second;
    g.lengths[i] = (mesh.positions[edges[i].first] - mesh.positions[edges[i].second]).norm();
  }
  return g;
}

std::vector<uint32_t> ConnectedComponents(const VertexGraph& graph, uint32_t* count) {
  const size_t n = graph.num_vertices();
  constexpr uint32_t kNone = std::numeric_limits<uint32_t>::max();
  std::vector<uint32_t> comp(n, kNone);
  std::vector<uint32_t> stack;
  uint32_t c = 0;
  for (uint32_t s = 0; s < n; ++s) {
    if (comp[s] != kNone) continue;
    comp[s] = c;
    stack.push_back(s);
    while (!stack.empty()) {
      const uint32_t v = stack.back();
      stack.pop_back();
      for (uint32_t e = graph.offsets[v]; e < graph.offsets[v + 1]; ++e) {
        const uint32_t w = graph.targets[e];
        if (comp[w] == kNone) {
          comp[w] = c;
          stack.push_back(w);
        }
      }
    }
    ++c;
  }
  if (count) *count = c;
  return comp;
}

std::vector<double> Dijkstra(const VertexGraph& graph, const std::vector<uint32_t>& sources) {
  const size_t n = graph.num_vertices();
  std::vector<double> dist(n, std::numeric_limits<double>::infinity());
  using Item = std::pair<double, uint32_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
  for (uint32_t s : sources) {
    if (s < n && dist[s] > 0.0) {
      dist[s] = 0.0;
      queue.emplace(0.0, s);
    }
  }
  while (!queue.empty()) {
    const auto [d, v] = queue.top();
    queue.pop();
    if (d > dist[v]) continue;
    for (uint32_t e = graph.offsets[v]; e < graph.offsets[v + 1]; ++e) {
      const uint32_t w = graph.targets[e];
      const double nd = d + graph.lengths[e];
      if (nd < dist[w]) {
        dist[w] = nd;
        queue.emplace(nd, w);
      }
    }
  }
  return dist;
}

}  // namespace hullcast::tracking
