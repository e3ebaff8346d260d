#include "tracking/frame_features.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <unordered_map>

#include <tbb/parallel_invoke.h>

#include "tracking/eccentricity.h"

namespace hullcast::tracking {
namespace {

// Eccentricity on the patch graph: cells of `cell` metres, linked where a mesh
// edge joins two of them (length = distance between the cells' centroids),
// each cell weighted by its vertex count.
std::vector<float> PatchEccentricity(const std::vector<Eigen::Vector3d>& positions, const VertexGraph& graph,
                                     double cell, int samples) {
  const size_t n = positions.size();
  std::vector<uint32_t> cell_of(n);
  std::unordered_map<uint64_t, uint32_t> cells;
  cells.reserve(n / 4 + 1);
  std::vector<Eigen::Vector3d> centroid;
  std::vector<double> weight;
  auto key = [&](const Eigen::Vector3d& p) {
    const auto q = [&](double x) { return static_cast<uint64_t>(static_cast<int64_t>(std::floor(x / cell)) + (1 << 20)) & 0x1FFFFF; };
    return (q(p.x()) << 42) | (q(p.y()) << 21) | q(p.z());
  };
  for (size_t v = 0; v < n; ++v) {
    auto [it, fresh] = cells.try_emplace(key(positions[v]), static_cast<uint32_t>(centroid.size()));
    if (fresh) {
      centroid.emplace_back(Eigen::Vector3d::Zero());
      weight.push_back(0.0);
    }
    cell_of[v] = it->second;
    centroid[it->second] += positions[v];
    weight[it->second] += 1.0;
  }
  const size_t m = centroid.size();
  for (size_t c = 0; c < m; ++c) centroid[c] /= weight[c];
  std::vector<uint64_t> links;  // (a << 32 | b), a < b
  for (uint32_t v = 0; v < n; ++v) {
    if (v + 1 >= graph.offsets.size()) break;
    for (uint32_t e = graph.offsets[v]; e < graph.offsets[v + 1]; ++e) {
      const uint32_t a = cell_of[v], b = cell_of[graph.targets[e]];
      if (a < b) links.push_back((uint64_t{a} << 32) | b);
    }
  }
  std::sort(links.begin(), links.end());
  links.erase(std::unique(links.begin(), links.end()), links.end());
  VertexGraph patches;
  patches.offsets.assign(m + 1, 0);
  for (const uint64_t l : links) {
    ++patches.offsets[(l >> 32) + 1];
    ++patches.offsets[(l & 0xFFFFFFFFu) + 1];
  }
  for (size_t c = 0; c < m; ++c) patches.offsets[c + 1] += patches.offsets[c];
  patches.targets.resize(patches.offsets[m]);
  patches.lengths.resize(patches.offsets[m]);
  std::vector<uint32_t> fill(patches.offsets.begin(), patches.offsets.end() - 1);
  for (const uint64_t l : links) {
    const uint32_t a = static_cast<uint32_t>(l >> 32), b = static_cast<uint32_t>(l & 0xFFFFFFFFu);
    const double len = (centroid[a] - centroid[b]).norm();
    patches.targets[fill[a]] = b;
    patches.lengths[fill[a]++] = len;
    patches.targets[fill[b]] = a;
    patches.lengths[fill[b]++] = len;
  }
  const std::vector<double> e = GeodesicEccentricity(patches, samples, &weight);
  std::vector<float> out(n);
  for (size_t v = 0; v < n; ++v) out[v] = static_cast<float>(e[cell_of[v]]);
  return out;
}

}  // namespace

Status FrameFeatureOptions::Validate() const {
  if (eccentricity && !(patch_cell_edges > 0.0)) {
    return InvalidArgumentError("frame features: patch_cell_edges must be > 0");
  }
  if (eccentricity && eccentricity_samples < 2) {
    return InvalidArgumentError("frame features: eccentricity_samples must be >= 2");
  }
  return Status::Ok();
}

std::unique_ptr<FrameGeometry> FrameGeometry::Build(const TriangleMesh& mesh, const FrameFeatureOptions& options) {
  std::unique_ptr<FrameGeometry> g(new FrameGeometry());
  g->positions_ = mesh.positions;
  g->faces_ = mesh.faces;
  if (mesh.has_normals()) {
    g->normals_ = mesh.normals;
  } else {
    TriangleMesh copy;
    copy.positions = mesh.positions;
    copy.faces = mesh.faces;
    copy.ComputeVertexNormals();
    g->normals_ = std::move(copy.normals);
  }
  // The kd-tree and the graph (with the eccentricity on it) are independent:
  // built side by side.
  tbb::parallel_invoke([&] { g->index_ = std::make_unique<PointIndex>(g->positions_); },
                       [&] { g->BuildGraphAndEccentricity(mesh, options); });
  g->use_diameter_ = options.shape_diameter;
  g->diameter_.assign(g->positions_.size(), std::numeric_limits<float>::quiet_NaN());
  return g;
}

void FrameGeometry::BuildGraphAndEccentricity(const TriangleMesh& mesh, const FrameFeatureOptions& options) {
  graph_ = BuildVertexGraph(mesh);
  if (options.eccentricity) {
    double edge = 0.0;
    size_t edges = 0;
    for (const double l : graph_.lengths) edge += l, ++edges;
    edge = edges ? edge / static_cast<double>(edges) : 0.0;
    if (edge > 0.0) {
      eccentricity_ = PatchEccentricity(positions_, graph_, options.patch_cell_edges * edge,
                                      options.eccentricity_samples);
    } else {
      eccentricity_.assign(positions_.size(), 0.0f);
    }
  }
}

void FrameGeometry::PrepareDiameters() const {
  if (!use_diameter_ || scene_ || scene_failed_) return;
  auto built = RayScene::Build(positions_, faces_, /*fast_build=*/true);
  if (built.ok()) {
    scene_.emplace(std::move(*built));
  } else {
    scene_failed_ = true;
  }
}

float FrameGeometry::Diameter(uint32_t v) const {
  constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
  if (!use_diameter_ || v >= diameter_.size()) return kNaN;
  // Relaxed atomic access: concurrent callers (the tracker registers
  // segments in parallel) compute the same value for a vertex.
  std::atomic_ref<float> cached(diameter_[v]);
  const float known = cached.load(std::memory_order_relaxed);
  if (!std::isnan(known)) return known < 0.0f ? kNaN : known;
  PrepareDiameters();
  float d = -1.0f;
  // Start just inside the surface so the vertex's own faces are not hit.
  const Eigen::Vector3d n = normals_[v];
  if (scene_ && n.squaredNorm() > 0.5) {  // an isolated vertex has no normal to cast along
    rays_.fetch_add(1, std::memory_order_relaxed);
    const double hit = scene_->FirstHit(positions_[v] - 1e-4 * n, -n, 1e-4, std::numeric_limits<double>::infinity());
    if (std::isfinite(hit)) d = static_cast<float>(hit);
  }
  cached.store(d, std::memory_order_relaxed);
  return d < 0.0f ? kNaN : d;
}

}  // namespace hullcast::tracking
