// Interior points (§2.4.1): from each vertex a ray along the inward normal
// measures the local thickness (the shape diameter function of Shapira et al.
// 2008); the vertex maps to the point halfway along that "medial vector".
// Outliers that disagree with their neighbours are replaced and the medial
// vectors are smoothed, so the points gather near the medial axis.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "core/mesh.h"
#include "core/status.h"
#include "tracking/mesh_graph.h"
#include "tracking/ray_scene.h"

namespace hullcast::tracking {

struct InteriorPointOptions {
  // Rays per vertex: the inward normal plus (cone_rays - 1) rays on a cone
  // around it; the median hit distance is the thickness (Shapira et al. use a
  // cone too: one ray is easily fooled by a sliver or a crease).
  int cone_rays = 5;
  double cone_half_angle_deg = 20.0;
  // A thickness more than outlier_ratio× (or less than 1/outlier_ratio×) the
  // median over the 2-ring is replaced by that median.
  double outlier_ratio = 2.0;
  // Passes of 1-ring averaging of the medial vectors.
  int smoothing_iterations = 2;
  Status Validate() const;
};

struct InteriorPoints {
  std::vector<Eigen::Vector3d> points;  // one per mesh vertex
  std::vector<double> thickness;        // shape diameter per vertex (after clean-up)
  size_t misses = 0;                    // vertices whose rays all missed (open mesh, flipped normal)
  size_t outliers = 0;                  // thickness values replaced by the neighbourhood median
};

// `mesh` must carry unit outward vertex normals; `scene` is built on the same mesh.
InteriorPoints ComputeInteriorPoints(const TriangleMesh& mesh, const VertexGraph& graph, const RayScene& scene,
                                     const InteriorPointOptions& options);

}  // namespace hullcast::tracking
