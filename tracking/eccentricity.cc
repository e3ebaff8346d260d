#include "tracking/eccentricity.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace hullcast::tracking {

std::vector<double> GeodesicEccentricity(const VertexGraph& graph, int samples) {
  const size_t n = graph.num_vertices();
  std::vector<double> mean(n, 0.0);
  if (n == 0) return mean;
  uint32_t num_components = 0;
  const std::vector<uint32_t> comp = ConnectedComponents(graph, &num_components);
  std::vector<std::vector<uint32_t>> members(num_components);
  for (uint32_t v = 0; v < n; ++v) members[comp[v]].push_back(v);

  std::vector<double> sum(n, 0.0), nearest(n);
  for (uint32_t c = 0; c < num_components; ++c) {
    const auto& vs = members[c];
    // Centres in proportion to the component's size, at least 4 (or all of it).
    const size_t want = std::min(vs.size(), std::max<size_t>(4, static_cast<size_t>(std::ceil(
                                                                   static_cast<double>(samples) * vs.size() / n))));
    for (uint32_t v : vs) nearest[v] = std::numeric_limits<double>::infinity();
    uint32_t centre = vs[0];
    size_t used = 0;
    for (size_t s = 0; s < want; ++s) {
      const std::vector<double> d = Dijkstra(graph, {centre});
      ++used;
      double far = -1.0;
      uint32_t next = centre;
      for (uint32_t v : vs) {
        const double dv = std::isfinite(d[v]) ? d[v] : 0.0;
        sum[v] += dv;
        nearest[v] = std::min(nearest[v], dv);
        if (nearest[v] > far) {
          far = nearest[v];
          next = v;
        }
      }
      if (far <= 0.0) break;
      centre = next;
    }
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (uint32_t v : vs) {
      mean[v] = sum[v] / static_cast<double>(used);
      lo = std::min(lo, mean[v]);
      hi = std::max(hi, mean[v]);
    }
    for (uint32_t v : vs) mean[v] = hi > lo ? (mean[v] - lo) / (hi - lo) : 0.0;
  }
  return mean;
}

}  // namespace hullcast::tracking
