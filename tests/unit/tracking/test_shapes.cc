#include "tests/unit/tracking/test_shapes.h"

#include <algorithm>
#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <numbers>
#include <unordered_map>

namespace hullcast::tracking::testing {
namespace {

double CapsuleSdf(const Capsule& c, const Eigen::Vector3d& p) {
  const Eigen::Vector3d ab = c.b - c.a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0.0 ? std::clamp((p - c.a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (p - (c.a + t * ab)).norm() - c.radius;
}

}  // namespace

TriangleMesh MeshCapsuleUnion(const std::vector<Capsule>& parts, double cell) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -lo;
  for (const Capsule& c : parts) {
    lo = lo.cwiseMin(c.a.cwiseMin(c.b) - Eigen::Vector3d::Constant(c.radius));
    hi = hi.cwiseMax(c.a.cwiseMax(c.b) + Eigen::Vector3d::Constant(c.radius));
  }
  lo -= Eigen::Vector3d::Constant(2.0 * cell);
  hi += Eigen::Vector3d::Constant(2.0 * cell);
  const int nx = static_cast<int>(std::ceil((hi.x() - lo.x()) / cell)) + 1;
  const int ny = static_cast<int>(std::ceil((hi.y() - lo.y()) / cell)) + 1;
  const int nz = static_cast<int>(std::ceil((hi.z() - lo.z()) / cell)) + 1;
  auto node = [&](int i, int j, int k) { return (static_cast<int64_t>(k) * ny + j) * nx + i; };
  auto pos = [&](int64_t id) {
    const int i = static_cast<int>(id % nx), j = static_cast<int>((id / nx) % ny), k = static_cast<int>(id / (nx * ny));
    return Eigen::Vector3d(lo.x() + i * cell, lo.y() + j * cell, lo.z() + k * cell);
  };
  std::vector<double> f(static_cast<size_t>(nx) * ny * nz);
  for (int k = 0; k < nz; ++k) {
    for (int j = 0; j < ny; ++j) {
      for (int i = 0; i < nx; ++i) {
        const Eigen::Vector3d p = pos(node(i, j, k));
        double d = std::numeric_limits<double>::infinity();
        for (const Capsule& c : parts) d = std::min(d, CapsuleSdf(c, p));
        // No grid value exactly on the surface: keeps every case of marching
        // tetrahedra unambiguous and the output manifold.
        if (std::abs(d) < 1e-9) d = 1e-9;
        f[static_cast<size_t>(node(i, j, k))] = d;
      }
    }
  }
  TriangleMesh mesh;
  std::unordered_map<uint64_t, uint32_t> edge_vertex;
  auto vertex_on = [&](int64_t a, int64_t b) {
    if (a > b) std::swap(a, b);
    const uint64_t key = static_cast<uint64_t>(a) * static_cast<uint64_t>(nx) * ny * nz + static_cast<uint64_t>(b);
    auto it = edge_vertex.find(key);
    if (it != edge_vertex.end()) return it->second;
    const double fa = f[static_cast<size_t>(a)], fb = f[static_cast<size_t>(b)];
    const Eigen::Vector3d p = pos(a) + (pos(b) - pos(a)) * (fa / (fa - fb));
    const uint32_t id = mesh.AddVertex(p).value;
    edge_vertex.emplace(key, id);
    return id;
  };
  auto add = [&](uint32_t x, uint32_t y, uint32_t z, const Eigen::Vector3d& outward) {
    const Eigen::Vector3d n = (mesh.positions[y] - mesh.positions[x]).cross(mesh.positions[z] - mesh.positions[x]);
    if (n.dot(outward) >= 0.0) {
      mesh.AddFace(VertexId(x), VertexId(y), VertexId(z));
    } else {
      mesh.AddFace(VertexId(x), VertexId(z), VertexId(y));
    }
  };
  // Kuhn triangulation of each cube: six tetrahedra along the 0→7 diagonal,
  // consistent across neighbouring cubes.
  static constexpr std::array<std::array<int, 3>, 6> kPerms = {
      {{1, 2, 4}, {1, 4, 2}, {2, 1, 4}, {2, 4, 1}, {4, 1, 2}, {4, 2, 1}}};
  for (int k = 0; k + 1 < nz; ++k) {
    for (int j = 0; j + 1 < ny; ++j) {
      for (int i = 0; i + 1 < nx; ++i) {
        auto corner = [&](int bits) { return node(i + (bits & 1), j + ((bits >> 1) & 1), k + ((bits >> 2) & 1)); };
        for (const auto& perm : kPerms) {
          const std::array<int64_t, 4> t = {corner(0), corner(perm[0]), corner(perm[0] | perm[1]), corner(7)};
          std::array<int64_t, 4> in{}, out{};
          int ni = 0, no = 0;
          for (int64_t v : t) {
            if (f[static_cast<size_t>(v)] < 0.0) {
              in[ni++] = v;
            } else {
              out[no++] = v;
            }
          }
          if (ni == 0 || no == 0) continue;
          if (ni == 1 || no == 1) {
            const bool lone_in = ni == 1;
            const int64_t lone = lone_in ? in[0] : out[0];
            const auto& others = lone_in ? out : in;
            const uint32_t a = vertex_on(lone, others[0]), b = vertex_on(lone, others[1]),
                           c = vertex_on(lone, others[2]);
            const Eigen::Vector3d outward = lone_in ? Eigen::Vector3d(pos(others[0]) - pos(lone))
                                                    : Eigen::Vector3d(pos(lone) - pos(others[0]));
            add(a, b, c, outward);
          } else {
            const uint32_t q0 = vertex_on(in[0], out[0]), q1 = vertex_on(in[0], out[1]), q2 = vertex_on(in[1], out[1]),
                           q3 = vertex_on(in[1], out[0]);
            const Eigen::Vector3d outward = pos(out[0]) + pos(out[1]) - pos(in[0]) - pos(in[1]);
            add(q0, q1, q2, outward);
            add(q0, q2, q3, outward);
          }
        }
      }
    }
  }
  std::vector<int32_t> part(mesh.num_vertices());
  for (size_t v = 0; v < mesh.num_vertices(); ++v) {
    double best = std::numeric_limits<double>::infinity();
    for (const Capsule& c : parts) {
      const double d = CapsuleSdf(c, mesh.positions[v]);
      if (d < best) {
        best = d;
        part[v] = c.part;
      }
    }
  }
  mesh.int_attributes["part"] = std::move(part);
  return mesh;
}

std::vector<Capsule> Star(int arms, double arm_length, double arm_radius, double ball_radius) {
  std::vector<Capsule> out;
  out.push_back({Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), ball_radius, 0});
  // Fibonacci sphere directions: well spread for any count.
  const double golden = std::numbers::pi * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < arms; ++i) {
    const double z = 1.0 - 2.0 * (i + 0.5) / arms;
    const double r = std::sqrt(1.0 - z * z);
    const Eigen::Vector3d d(r * std::cos(golden * i), r * std::sin(golden * i), z);
    out.push_back({d * (0.5 * ball_radius), d * (ball_radius + arm_length), arm_radius, i + 1});
  }
  return out;
}

std::vector<Capsule> LShape() {
  return {{Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0.6, 0, 0), 0.1, 0},
          {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0, 0.6, 0), 0.1, 1}};
}

std::vector<Capsule> Dumbbell() {
  return {{Eigen::Vector3d(-0.4, 0, 0), Eigen::Vector3d(-0.4, 0, 0), 0.2, 0},
          {Eigen::Vector3d(0.4, 0, 0), Eigen::Vector3d(0.4, 0, 0), 0.2, 1},
          {Eigen::Vector3d(-0.3, 0, 0), Eigen::Vector3d(0.3, 0, 0), 0.05, 2}};
}

std::vector<Capsule> StickFigure() {
  using V = Eigen::Vector3d;
  return {
      {V(0, 0, 0.95), V(0, 0, 1.35), 0.15, 0},          // torso
      {V(0, 0, 1.59), V(0, 0, 1.59), 0.11, 1},          // head (overlaps the torso: one closed surface)
      {V(0.18, 0, 1.42), V(0.45, 0, 1.22), 0.05, 2},    // right upper arm
      {V(0.45, 0, 1.22), V(0.47, -0.28, 1.22), 0.045, 3}, // right forearm (elbow bent 90°)
      {V(-0.18, 0, 1.42), V(-0.45, 0, 1.22), 0.05, 4},  // left upper arm
      {V(-0.45, 0, 1.22), V(-0.47, -0.28, 1.22), 0.045, 5}, // left forearm
      {V(0.09, 0, 0.85), V(0.16, 0, 0.07), 0.07, 6},    // right leg
      {V(-0.09, 0, 0.85), V(-0.16, 0, 0.07), 0.07, 7},  // left leg
  };
}

std::string LoadAverageText() {
  double load[3] = {0.0, 0.0, 0.0};
  if (getloadavg(load, 3) != 3) return "load average unknown";
  char text[96];
  std::snprintf(text, sizeof text, "load average %.2f %.2f %.2f (1/5/15 min)", load[0], load[1], load[2]);
  return text;
}

}  // namespace hullcast::tracking::testing
