#include "tracking/interior_points.h"

#include <algorithm>
#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <numbers>

namespace hullcast::tracking {

Status InteriorPointOptions::Validate() const {
  if (cone_rays < 1 || cone_rays > 64) return InvalidArgumentError("interior points: cone_rays must be in [1, 64]");
  if (!(cone_half_angle_deg >= 0.0 && cone_half_angle_deg < 80.0)) {
    return InvalidArgumentError("interior points: cone_half_angle_deg must be in [0, 80)");
  }
  if (!(outlier_ratio > 1.0)) return InvalidArgumentError("interior points: outlier_ratio must be > 1");
  if (smoothing_iterations < 0) return InvalidArgumentError("interior points: smoothing_iterations must be >= 0");
  return Status::Ok();
}

namespace {

double Median(std::vector<double>& v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  const size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(mid), v.end());
  return v[mid];
}

}  // namespace

InteriorPoints ComputeInteriorPoints(const TriangleMesh& mesh, const VertexGraph& graph, const RayScene& scene,
                                     const InteriorPointOptions& options) {
  const size_t n = mesh.num_vertices();
  InteriorPoints out;
  out.points.resize(n);
  out.thickness.assign(n, std::numeric_limits<double>::quiet_NaN());
  const double edge = std::max(mesh.AverageEdgeLength(), 1e-9);
  const double t_near = 1e-3 * edge;
  const double cone = options.cone_half_angle_deg * std::numbers::pi / 180.0;

  // All thickness rays in one batch (Embree's stream API), the cone of each
  // vertex contiguous.
  const size_t per = static_cast<size_t>(options.cone_rays);
  // Reused per thread: arrays of this size allocated afresh every frame
  // cost hundreds of page faults per frame.
  thread_local std::vector<Eigen::Vector3d> origins, dirs;
  thread_local std::vector<double> t_hit;
  origins.clear();
  dirs.clear();
  origins.reserve(n * per);
  dirs.reserve(n * per);
  std::vector<uint8_t> cast(n, 0);
  for (size_t v = 0; v < n; ++v) {
    const Eigen::Vector3d& p = mesh.positions[v];
    const Eigen::Vector3d inward = -mesh.normals[v];
    if (inward.squaredNorm() < 0.5) continue;  // zero normal: no face of non-zero area
    cast[v] = 1;
    // An orthonormal frame around the inward direction for the cone rays.
    const Eigen::Vector3d helper = std::abs(inward.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
    const Eigen::Vector3d u = inward.cross(helper).normalized();
    const Eigen::Vector3d w = inward.cross(u);
    for (int r = 0; r < options.cone_rays; ++r) {
      Eigen::Vector3d dir = inward;
      if (r > 0) {
        const double phi = 2.0 * std::numbers::pi * (r - 1) / (options.cone_rays - 1);
        dir = std::cos(cone) * inward + std::sin(cone) * (std::cos(phi) * u + std::sin(phi) * w);
      }
      origins.push_back(p);
      dirs.push_back(dir);
    }
  }
  scene.FirstHitBatch(origins, dirs, t_near, t_hit);
  std::vector<double> hits;
  size_t ray = 0;
  for (size_t v = 0; v < n; ++v) {
    if (!cast[v]) continue;
    const Eigen::Vector3d inward = -mesh.normals[v];
    hits.clear();
    for (size_t r = 0; r < per; ++r, ++ray) {
      // Project the cone ray's hit on the normal: the thickness along the normal.
      if (std::isfinite(t_hit[ray])) hits.push_back(t_hit[ray] * dirs[ray].dot(inward));
    }
    if (!hits.empty()) out.thickness[v] = Median(hits);
  }

  // Fill misses from their neighbours (several passes reach into larger holes).
  for (size_t v = 0; v < n; ++v) out.misses += std::isnan(out.thickness[v]) ? 1 : 0;
  for (int pass = 0; pass < 8 && out.misses > 0; ++pass) {
    bool changed = false;
    std::vector<double> next = out.thickness;
    for (uint32_t v = 0; v < n; ++v) {
      if (!std::isnan(out.thickness[v])) continue;
      hits.clear();
      for (uint32_t e = graph.offsets[v]; e < graph.offsets[v + 1]; ++e) {
        const double t = out.thickness[graph.targets[e]];
        if (!std::isnan(t)) hits.push_back(t);
      }
      if (!hits.empty()) {
        next[v] = Median(hits);
        changed = true;
      }
    }
    out.thickness.swap(next);
    if (!changed) break;
  }
  for (double& t : out.thickness) {
    if (std::isnan(t)) t = 2.0 * edge;  // an isolated piece without any hit: thin by assumption
  }

  // Outliers against the 2-ring median: a ray that slipped through a crease or
  // ran along a limb (the end cap of a capsule sees the whole limb) is replaced.
  {
    std::vector<double> cleaned = out.thickness;
    // The 2-ring is gathered with per-vertex stamps (no sort): this loop
    // visits ~40 neighbour entries per vertex.
    std::vector<uint32_t> stamp(n, UINT32_MAX);
    for (uint32_t v = 0; v < n; ++v) {
      hits.clear();
      stamp[v] = v;
      for (uint32_t e = graph.offsets[v]; e < graph.offsets[v + 1]; ++e) {
        const uint32_t a = graph.targets[e];
        if (stamp[a] != v) {
          stamp[a] = v;
          hits.push_back(out.thickness[a]);
        }
        for (uint32_t e2 = graph.offsets[a]; e2 < graph.offsets[a + 1]; ++e2) {
          const uint32_t b = graph.targets[e2];
          if (stamp[b] != v) {
            stamp[b] = v;
            hits.push_back(out.thickness[b]);
          }
        }
      }
      if (hits.size() < 3) continue;
      const double med = Median(hits);
      const double t = out.thickness[v];
      if (t > options.outlier_ratio * med || t * options.outlier_ratio < med) {
        cleaned[v] = med;
        ++out.outliers;
      }
    }
    out.thickness.swap(cleaned);
  }

  // Medial vectors m = -n·thickness, averaged over 1-rings so neighbouring
  // points agree (§2.4.1); the interior point is the vertex plus half of it.
  std::vector<Eigen::Vector3d> m(n), next(n);
  for (size_t v = 0; v < n; ++v) m[v] = -mesh.normals[v] * out.thickness[v];
  for (int it = 0; it < options.smoothing_iterations; ++it) {
    for (uint32_t v = 0; v < n; ++v) {
      Eigen::Vector3d sum = m[v];
      for (uint32_t e = graph.offsets[v]; e < graph.offsets[v + 1]; ++e) sum += m[graph.targets[e]];
      next[v] = sum / static_cast<double>(1 + graph.degree(v));
    }
    m.swap(next);
  }
  for (size_t v = 0; v < n; ++v) {
    // Keep the length of the cleaned thickness: averaging opposed vectors
    // (around a thin tip) would otherwise shrink them to the surface.
    const double len = m[v].norm();
    const Eigen::Vector3d dir = len > 1e-12 ? Eigen::Vector3d(m[v] / len) : Eigen::Vector3d(-mesh.normals[v]);
    out.points[v] = mesh.positions[v] + 0.5 * out.thickness[v] * dir;
  }
  return out;
}

}  // namespace hullcast::tracking
