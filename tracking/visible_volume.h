// The visible volume from a viewpoint (§2.4.2): grown over the medial graph
// along shortest paths from the viewpoint (the *medial tree*); a node joins
// when every vertex of its surface ring is visible from the viewpoint. A node
// whose ring is partly hidden is an *occluding tip*: the tree is chopped there.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "core/mesh.h"
#include "core/status.h"
#include "tracking/medial_graph.h"
#include "tracking/ray_scene.h"

namespace hullcast::tracking {

// Visibility of surface vertices from a viewpoint, cached: the rings of
// neighbouring nodes overlap heavily, so each vertex is tested once per
// viewpoint, and the untested vertices of a ring go to Embree as one batch.
// The cache of a viewpoint is kept when the next one is set: the recursion
// of §2.4.3 grows volumes from the same tips again inside different parent
// volumes (a limb's tip is a tip of the torso's volume and of every volume
// around it), and whether a segment is blocked by the mesh does not depend on
// the volume it is asked for, so those volumes cast no ray twice.
class VisibilityOracle {
 public:
  // `margin`: hits closer than this to the target vertex do not count (the
  // faces around the vertex itself, grazing rays at its rim).
  VisibilityOracle(const TriangleMesh& mesh, const RayScene& scene, double margin);
  void SetViewpoint(const Eigen::Vector3d& viewpoint);
  const Eigen::Vector3d& viewpoint() const { return viewpoint_; }
  // Number of vertices of `ring` hidden from the viewpoint. When the vertices
  // already tested for this viewpoint show more than `enough` hidden ones,
  // the count of those is returned without casting rays for the rest (the
  // caller only asks whether the count exceeds `enough`).
  size_t CountBlocked(const std::vector<uint32_t>& ring, size_t enough = SIZE_MAX);
  // The same for the ring of medial node `node`, whose answer (with this
  // `enough`) is kept per viewpoint: a viewpoint grown again inside another
  // parent volume (a tip of several volumes) then reads the answer instead
  // of walking the ring's vertices again.
  size_t CountBlockedNode(uint32_t node, const std::vector<uint32_t>& ring, size_t enough);
  bool Blocked(uint32_t vertex);
  size_t rays() const { return rays_; }
  size_t viewpoints_reused() const { return reused_; }

 private:
  static constexpr uint8_t kUnknown = 0, kVisible = 1, kHidden = 2;
  // Cached states of all viewpoints are dropped past this many bytes (a guard
  // for meshes far finer than the simplification's target).
  static constexpr size_t kMaxCacheBytes = size_t{32} << 20;
  const TriangleMesh& mesh_;
  const RayScene& scene_;
  double margin_;
  Eigen::Vector3d viewpoint_ = Eigen::Vector3d::Zero();
  // Per viewpoint (exact coordinates: a viewpoint is a medial node): per
  // vertex kUnknown / kVisible / kHidden, and per node the (enough, count)
  // answered for its ring (count -1: not asked yet).
  struct ViewState {
    Eigen::Vector3d viewpoint;
    std::vector<uint8_t> state;
    std::vector<std::pair<int64_t, int64_t>> node_answers;
  };
  std::vector<ViewState> cache_;
  std::vector<uint8_t>* state_ = nullptr;
  std::vector<std::pair<int64_t, int64_t>>* node_answers_ = nullptr;
  std::vector<uint32_t> pending_;
  std::vector<Eigen::Vector3d> targets_, chunk_;
  std::vector<uint8_t> result_;
  size_t rays_ = 0, reused_ = 0;
};

struct VisibleVolumeOptions {
  // Share of a ring's vertices that may be hidden before the node counts as
  // occluded: reconstructed surfaces are noisy and a single bump should not
  // chop a limb. 0 is the thesis' rule (every vertex visible).
  double max_blocked_fraction = 0.05;
  Status Validate() const;
};

struct VisibleVolume {
  uint32_t viewpoint = 0;
  std::vector<uint32_t> nodes;           // members, in order of medial-tree distance (viewpoint first)
  std::vector<uint32_t> occluding_tips;  // members whose child in the tree was occluded
  size_t occluded = 0;                   // nodes tested and found occluded
  std::vector<double> distance;          // per graph node: medial-tree distance (+inf outside)
  std::vector<uint32_t> surface;         // union of the members' rings (each vertex once, unordered)
  double extent = 0.0;                   // approximate diameter of `surface`
};

// Grows the volume from `viewpoint`, visiting only nodes with allowed[node] != 0
// when `allowed` is given (the recursion of §2.4.3 stays inside the parent volume).
VisibleVolume ComputeVisibleVolume(const MedialGraph& graph, const TriangleMesh& mesh, VisibilityOracle& oracle,
                                   uint32_t viewpoint, const std::vector<uint8_t>* allowed,
                                   const VisibleVolumeOptions& options);

// Approximate diameter of a vertex set: two farthest-point sweeps (at least half
// the true diameter, usually within a few percent of it).
double ApproximateDiameter(const std::vector<Eigen::Vector3d>& positions, const std::vector<uint32_t>& vertices);

}  // namespace hullcast::tracking
