// Ray casting against a triangle mesh with Embree 3: the shape diameter of
// §2.4.1 (first hit along the inward normal) and the visibility tests of §2.4.2
// (is the segment from a viewpoint to a surface vertex blocked by the mesh?).
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "core/mesh.h"
#include "core/status.h"

namespace hullcast::tracking {

class RayScene {
 public:
  // Builds the acceleration structure (BVH) for the mesh's faces. Faces with an
  // out-of-range index are skipped. Fails only when Embree reports an error.
  // `fast_build`: Embree's low build quality (a Morton-code BVH, several times
  // cheaper to build, slower to trace): for a scene rebuilt every frame that
  // traces only a few thousand rays (the tracker's shape diameters).
  static Result<RayScene> Build(const std::vector<Eigen::Vector3d>& positions,
                                const std::vector<Triangle>& faces, bool fast_build = false);
  ~RayScene();
  RayScene(RayScene&&) noexcept;
  RayScene& operator=(RayScene&&) noexcept;

  // Distance to the first surface hit along origin + t·direction (unit), t in
  // (t_near, t_far); +infinity when nothing is hit. Both sides of a triangle hit.
  double FirstHit(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double t_near,
                  double t_far) const;
  // Batched FirstHit: distances[i] for the ray origins[i] + t·directions[i]
  // (unit), t in (t_near, +inf), through Embree's stream API (rtcIntersect1M),
  // which beats one call per ray for the thousands of thickness rays of §2.4.1.
  void FirstHitBatch(const std::vector<Eigen::Vector3d>& origins, const std::vector<Eigen::Vector3d>& directions,
                     double t_near, std::vector<double>& distances) const;
  // True when the segment from `from` to `to`, shortened by `margin` at the `to`
  // end (so the faces around a target vertex do not hide it), crosses the mesh.
  bool Occluded(const Eigen::Vector3d& from, const Eigen::Vector3d& to, double margin) const;
  // Batched Occluded(from, targets[i], margin) → blocked[i] (0/1); uses Embree's
  // stream API, which is faster than one call per ray.
  void OccludedBatch(const Eigen::Vector3d& from, const std::vector<Eigen::Vector3d>& targets, double margin,
                     std::vector<uint8_t>& blocked) const;

  size_t num_triangles() const;

 private:
  RayScene();
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace hullcast::tracking
