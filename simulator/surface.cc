#include "simulator/surface.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <unordered_map>

#include <Eigen/Geometry>

namespace hullcast::sim {
namespace {

// The six Kuhn tetrahedra of the unit cube: paths 0 → e_a → e_a + e_b → 7 over
// the permutations (a, b, c) of the axes; corner bit 0 = x, bit 1 = y, bit 2 = z.
struct Tet {
  std::array<int, 4> corner;
  int orientation;  // sign of det[v1 - v0, v2 - v0, v3 - v0]
};

std::array<Tet, 6> KuhnTets() {
  const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  std::array<Tet, 6> tets;
  for (int i = 0; i < 6; ++i) {
    const int a = 1 << perms[i][0], b = 1 << perms[i][1];
    tets[i].corner = {0, a, a | b, 7};
    auto pos = [](int c) { return Eigen::Vector3d(c & 1, (c >> 1) & 1, (c >> 2) & 1); };
    const Eigen::Vector3d v0 = pos(0), v1 = pos(a), v2 = pos(a | b), v3 = pos(7);
    tets[i].orientation = (v1 - v0).cross(v2 - v0).dot(v3 - v0) > 0 ? 1 : -1;
  }
  return tets;
}

int PermutationParity(const std::array<int, 4>& order) {
  int inversions = 0;
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j) inversions += order[i] > order[j];
  return (inversions & 1) ? -1 : 1;
}

Eigen::Vector3d Gradient(const std::function<double(const Eigen::Vector3d&)>& f, const Eigen::Vector3d& p, double e) {
  Eigen::Vector3d g;
  for (int k = 0; k < 3; ++k) {
    Eigen::Vector3d d = Eigen::Vector3d::Zero();
    d[k] = e;
    g[k] = (f(p + d) - f(p - d)) / (2 * e);
  }
  return g;
}

}  // namespace

TriangleMesh ExtractIsosurface(const std::function<double(const Eigen::Vector3d&)>& field, const Eigen::Vector3d& lo,
                               const Eigen::Vector3d& hi, double step, int smoothing_iterations) {
  const Eigen::Vector3d origin = lo - Eigen::Vector3d::Constant(2 * step);
  const Eigen::Vector3i n = (((hi - lo) / step).array().ceil().cast<int>() + 5).matrix();
  const auto index = [&](int i, int j, int k) { return (static_cast<int64_t>(k) * n.y() + j) * n.x() + i; };
  const auto point = [&](int64_t id) {
    const int i = static_cast<int>(id % n.x()), j = static_cast<int>((id / n.x()) % n.y()),
              k = static_cast<int>(id / (static_cast<int64_t>(n.x()) * n.y()));
    return Eigen::Vector3d(origin + step * Eigen::Vector3d(i, j, k));
  };
  std::vector<double> value(static_cast<size_t>(n.x()) * n.y() * n.z());
  for (int k = 0; k < n.z(); ++k)
    for (int j = 0; j < n.y(); ++j)
      for (int i = 0; i < n.x(); ++i) {
        double v = field(origin + step * Eigen::Vector3d(i, j, k));
        if (v == 0) v = 1e-12;  // no vertex exactly on the level set: keeps the output manifold
        value[index(i, j, k)] = v;
      }

  TriangleMesh mesh;
  std::unordered_map<uint64_t, uint32_t> edge_vertex;
  const int64_t total = static_cast<int64_t>(value.size());
  auto vertex_on = [&](int64_t a, int64_t b) {
    if (a > b) std::swap(a, b);
    const uint64_t key = static_cast<uint64_t>(a) * static_cast<uint64_t>(total) + static_cast<uint64_t>(b);
    auto it = edge_vertex.find(key);
    if (it != edge_vertex.end()) return VertexId(it->second);
    const double fa = value[a], fb = value[b];
    const double t = fa / (fa - fb);
    const VertexId v = mesh.AddVertex(point(a) + t * (point(b) - point(a)));
    edge_vertex.emplace(key, v.value);
    return v;
  };

  const std::array<Tet, 6> tets = KuhnTets();
  for (int k = 0; k + 1 < n.z(); ++k)
    for (int j = 0; j + 1 < n.y(); ++j)
      for (int i = 0; i + 1 < n.x(); ++i) {
        std::array<int64_t, 8> id;
        int inside = 0;
        for (int c = 0; c < 8; ++c) {
          id[c] = index(i + (c & 1), j + ((c >> 1) & 1), k + ((c >> 2) & 1));
          inside += value[id[c]] < 0;
        }
        if (inside == 0 || inside == 8) continue;
        for (const Tet& tet : tets) {
          std::array<int, 4> in, out;
          int ni = 0, no = 0;
          for (int q = 0; q < 4; ++q) {
            if (value[id[tet.corner[q]]] < 0) in[ni++] = q;
            else out[no++] = q;
          }
          if (ni == 0 || ni == 4) continue;
          auto g = [&](int q) { return id[tet.corner[q]]; };
          if (ni == 1 || ni == 3) {
            // Reorder as (lone, x, y, z); for a positive tet (lone inside) the
            // triangle on edges lone–x, lone–y, lone–z faces like face (x, y, z),
            // which points away from the lone vertex.
            const int lone = ni == 1 ? in[0] : out[0];
            std::array<int, 4> order{lone, 0, 0, 0};
            int m = 1;
            for (int q = 0; q < 4; ++q)
              if (q != lone) order[m++] = q;
            int sign = tet.orientation * PermutationParity(order) * (ni == 1 ? 1 : -1);
            VertexId a = vertex_on(g(lone), g(order[1])), b = vertex_on(g(lone), g(order[2])),
                     c = vertex_on(g(lone), g(order[3]));
            if (sign > 0) mesh.AddFace(a, b, c);
            else mesh.AddFace(a, c, b);
          } else {
            // Two inside (i0, i1), two outside (o0, o1): the quad
            // (i0o0, i0o1, i1o1, i1o0) faces the outside for a positive (i0, i1, o0, o1).
            const std::array<int, 4> order{in[0], in[1], out[0], out[1]};
            const int sign = tet.orientation * PermutationParity(order);
            VertexId q0 = vertex_on(g(in[0]), g(out[0])), q1 = vertex_on(g(in[0]), g(out[1])),
                     q2 = vertex_on(g(in[1]), g(out[1])), q3 = vertex_on(g(in[1]), g(out[0]));
            if (sign > 0) {
              mesh.AddFace(q0, q1, q2);
              mesh.AddFace(q0, q2, q3);
            } else {
              mesh.AddFace(q0, q2, q1);
              mesh.AddFace(q0, q3, q2);
            }
          }
        }
      }

  // Laplacian smoothing + projection onto the level set (connectivity unchanged).
  if (smoothing_iterations > 0) {
    std::vector<std::vector<uint32_t>> nbr(mesh.num_vertices());
    for (const Triangle& f : mesh.faces)
      for (int e = 0; e < 3; ++e) {
        nbr[f[e].value].push_back(f[(e + 1) % 3].value);
        nbr[f[(e + 1) % 3].value].push_back(f[e].value);
      }
    for (auto& list : nbr) {
      std::sort(list.begin(), list.end());
      list.erase(std::unique(list.begin(), list.end()), list.end());
    }
    std::vector<Eigen::Vector3d> next(mesh.num_vertices());
    for (int it = 0; it < smoothing_iterations; ++it) {
      for (size_t v = 0; v < mesh.num_vertices(); ++v) {
        Eigen::Vector3d avg = Eigen::Vector3d::Zero();
        for (uint32_t u : nbr[v]) avg += mesh.positions[u];
        avg /= static_cast<double>(std::max<size_t>(1, nbr[v].size()));
        Eigen::Vector3d p = 0.5 * (mesh.positions[v] + avg);
        for (int newton = 0; newton < 2; ++newton) {
          const Eigen::Vector3d gr = Gradient(field, p, 0.1 * step);
          const double g2 = gr.squaredNorm();
          if (g2 < 1e-12) break;
          p -= field(p) / g2 * gr;
        }
        // Never move a vertex farther than a cell: keeps the smoothing local.
        if ((p - mesh.positions[v]).norm() > step) p = mesh.positions[v];
        next[v] = p;
      }
      mesh.positions.swap(next);
    }
  }
  return mesh;
}

TriangleMesh LatheMesh(const std::vector<std::pair<double, double>>& profile, int segments) {
  TriangleMesh mesh;
  const int rings = static_cast<int>(profile.size()) - 2;  // rings between the poles
  const VertexId bottom = mesh.AddVertex({0, 0, profile.front().first});
  for (int r = 0; r < rings; ++r) {
    const auto [z, radius] = profile[r + 1];
    for (int s = 0; s < segments; ++s) {
      const double a = 2 * M_PI * s / segments;
      mesh.AddVertex({radius * std::cos(a), radius * std::sin(a), z});
    }
  }
  const VertexId top = mesh.AddVertex({0, 0, profile.back().first});
  auto ring = [&](int r, int s) { return VertexId(static_cast<uint32_t>(1 + r * segments + (s % segments))); };
  for (int s = 0; s < segments; ++s) mesh.AddFace(bottom, ring(0, s + 1), ring(0, s));
  for (int r = 0; r + 1 < rings; ++r)
    for (int s = 0; s < segments; ++s) {
      mesh.AddFace(ring(r, s), ring(r, s + 1), ring(r + 1, s + 1));
      mesh.AddFace(ring(r, s), ring(r + 1, s + 1), ring(r + 1, s));
    }
  for (int s = 0; s < segments; ++s) mesh.AddFace(top, ring(rings - 1, s), ring(rings - 1, s + 1));
  return mesh;
}

}  // namespace hullcast::sim
