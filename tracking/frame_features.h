// Per-frame surface features for the temporal part (§3.3.1): the thesis
// rejects ICP pairs whose points disagree in shape diameter (local thickness,
// Shapira et al. 2008) or geodesic eccentricity (protrusions, Hilaga et al.
// 2001), not only in normal direction, so that a hand resting on the belly is
// not registered onto the belly. Both are computed with cheap estimators,
// because they are needed on every frame of the live stream (issue 7 budgets
// 10 ms for the whole online update):
// - shape diameter: one ray along the inward normal (the static segmentation
//   uses a cone of rays and outlier removal; one ray is enough to tell a 6 cm
//   wrist from a 30 cm torso), cast lazily only for the vertices ICP pairs
//   with, and cached;
// - eccentricity: tracking/eccentricity.h on a coarse patch graph (the
//   thesis' approximation, §4.4.1): vertices are grouped into grid cells of a
//   few edge lengths, cells are linked where mesh edges cross, and every
//   vertex takes its cell's value (Dijkstra over all vertices of a 13k-vertex
//   hull costs milliseconds per source; over ~500 cells, microseconds).
// The same estimators run on the seed frame, so seed and target values are
// biased alike.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "core/mesh.h"
#include "core/status.h"
#include "tracking/mesh_graph.h"
#include "tracking/point_index.h"
#include "tracking/ray_scene.h"

namespace hullcast::tracking {

struct FrameFeatureOptions {
  bool shape_diameter = true;   // compute the (lazy) shape diameter at all
  bool eccentricity = true;
  int eccentricity_samples = 8;     // farthest-point centres on the patch graph
  double patch_cell_edges = 3.0;    // patch cell size in average edge lengths of the mesh
  Status Validate() const;
};

// One mesh frame as the tracker sees it: positions, unit normals, a kd-tree,
// the vertex graph and the features. Owns copies of positions and normals so
// it can be kept in the sliding window after the input mesh is gone.
class FrameGeometry {
 public:
  // `mesh` must be consistent (indices in range). Normals are computed when missing.
  static std::unique_ptr<FrameGeometry> Build(const TriangleMesh& mesh, const FrameFeatureOptions& options);

  const std::vector<Eigen::Vector3d>& positions() const { return positions_; }
  const std::vector<Eigen::Vector3d>& normals() const { return normals_; }
  const std::vector<Triangle>& faces() const { return faces_; }
  const PointIndex& index() const { return *index_; }
  const VertexGraph& graph() const { return graph_; }
  size_t size() const { return positions_.size(); }

  // Shape diameter at vertex v (metres); NaN when unknown (ray missed, disabled).
  // Lazily computed and cached. Safe to call from several threads once
  // PrepareDiameters() has run (two threads asking for one vertex may both
  // cast its ray; they store the same value).
  float Diameter(uint32_t v) const;
  // Builds the ray scene the diameters are cast against (if not yet built).
  void PrepareDiameters() const;
  // Normalised geodesic eccentricity in [0, 1]; NaN when disabled.
  float Eccentricity(uint32_t v) const {
    return eccentricity_.empty() ? std::numeric_limits<float>::quiet_NaN() : eccentricity_[v];
  }
  size_t diameter_rays() const { return rays_.load(std::memory_order_relaxed); }

 private:
  FrameGeometry() = default;
  void BuildGraphAndEccentricity(const TriangleMesh& mesh, const FrameFeatureOptions& options);
  std::vector<Eigen::Vector3d> positions_, normals_;
  std::vector<Triangle> faces_;
  std::unique_ptr<PointIndex> index_;
  VertexGraph graph_;
  std::vector<float> eccentricity_;
  bool use_diameter_ = true;
  mutable std::optional<RayScene> scene_;
  mutable bool scene_failed_ = false;
  mutable std::vector<float> diameter_;  // NaN-initialised cache; -1 = ray missed
  mutable std::atomic<size_t> rays_{0};
};

}  // namespace hullcast::tracking
