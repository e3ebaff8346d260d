#include "tracking/mesh_graph.h"

#include <algorithm>
#include <limits>
#include <queue>
#include <utility>

namespace hullcast::tracking {

VertexGraph BuildVertexGraph(const TriangleMesh& mesh) {
  // Rows are filled with every face's two neighbours of each corner, then
  // sorted and de-duplicated row by row: rows are short, so this is much
  // cheaper than sorting one global edge list.
  const size_t n = mesh.num_vertices();
  auto valid = [n](const Triangle& t) {
    return t[0].value < n && t[1].value < n && t[2].value < n && t[0] != t[1] && t[1] != t[2] && t[0] != t[2];
  };
  std::vector<uint32_t> start(n + 1, 0);
  for (const Triangle& t : mesh.faces) {
    if (!valid(t)) continue;
    for (int i = 0; i < 3; ++i) start[t[i].value + 1] += 2;
  }
  for (size_t i = 0; i < n; ++i) start[i + 1] += start[i];
  std::vector<uint32_t> raw(start[n]);
  std::vector<uint32_t> fill(start.begin(), start.end() - 1);
  for (const Triangle& t : mesh.faces) {
    if (!valid(t)) continue;
    for (int i = 0; i < 3; ++i) {
      const uint32_t v = t[i].value;
      raw[fill[v]++] = t[(i + 1) % 3].value;
      raw[fill[v]++] = t[(i + 2) % 3].value;
    }
  }
  VertexGraph g;
  g.offsets.assign(n + 1, 0);
  g.targets.reserve(raw.size() / 2 + n);
  for (size_t v = 0; v < n; ++v) {
    auto b = raw.begin() + start[v], e = raw.begin() + start[v + 1];
    std::sort(b, e);
    e = std::unique(b, e);
    for (auto it = b; it != e; ++it) g.targets.push_back(*it);
    g.offsets[v + 1] = static_cast<uint32_t>(g.targets.size());
  }
  g.lengths.resize(g.targets.size());
  for (size_t v = 0; v < n; ++v) {
    for (uint32_t e = g.offsets[v]; e < g.offsets[v + 1]; ++e) {
      g.lengths[e] = (mesh.positions[v] - mesh.positions[g.targets[e]]).norm();
    }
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
