#include "tracking/eccentricity.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace hullcast::tracking {

std::vector<double> GeodesicEccentricity(const VertexGraph& graph, int samples, const std::vector<double>* weights) {
  const size_t n = graph.num_vertices();
  std::vector<double> mean(n, 0.0);
  if (n == 0) return mean;
  uint32_t num_components = 0;
  const std::vector<uint32_t> comp = ConnectedComponents(graph, &num_components);
  std::vector<std::vector<uint32_t>> members(num_components);
  for (uint32_t v = 0; v < n; ++v) members[comp[v]].push_back(v);

  std::vector<double> nearest(n);
  std::vector<uint32_t> owner(n);
  std::vector<std::vector<double>> fields;
  for (uint32_t c = 0; c < num_components; ++c) {
    const auto& vs = members[c];
    // Centres in proportion to the component's size, at least 4 (or all of it).
    const size_t want = std::min(vs.size(), std::max<size_t>(4, static_cast<size_t>(std::ceil(
                                                                   static_cast<double>(samples) * vs.size() / n))));
    for (uint32_t v : vs) nearest[v] = std::numeric_limits<double>::infinity();
    fields.clear();
    uint32_t centre = vs[0];
    for (size_t s = 0; s < want; ++s) {
      fields.push_back(Dijkstra(graph, {centre}));
      const std::vector<double>& d = fields.back();
      double far = -1.0;
      uint32_t next = centre;
      for (uint32_t v : vs) {
        if (d[v] < nearest[v]) {
          nearest[v] = d[v];
          owner[v] = static_cast<uint32_t>(s);
        }
        if (nearest[v] > far) {
          far = nearest[v];
          next = v;
        }
      }
      if (far <= 0.0) break;
      centre = next;
    }
    // Each centre stands for the weight of its Voronoi cell.
    std::vector<double> cell(fields.size(), 0.0);
    for (uint32_t v : vs) cell[owner[v]] += weights ? (*weights)[v] : 1.0;
    double total = 0.0;
    for (double w : cell) total += w;
    if (total <= 0.0) total = 1.0;
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (uint32_t v : vs) {
      double sum = 0.0;
      for (size_t s = 0; s < fields.size(); ++s) sum += cell[s] * fields[s][v];
      mean[v] = sum / total;
      lo = std::min(lo, mean[v]);
      hi = std::max(hi, mean[v]);
    }
    for (uint32_t v : vs) mean[v] = hi > lo ? (mean[v] - lo) / (hi - lo) : 0.0;
  }
  return mean;
}

}  // namespace hullcast::tracking
