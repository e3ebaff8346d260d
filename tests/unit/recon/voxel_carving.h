// Voxel carving (space carving without photo-consistency): the independent
// baseline the EPVH tests compare volumes with and the benchmark compares speed
// with (issue 4: "an independent voxel-carving reconstruction, tests/ or bench/
// only"). A voxel is kept when its centre projects inside every mask that sees
// it; a view carves only what it sees: a centre behind the camera or outside
// its image is not carved by it, and an empty mask carves its whole frustum.
// EPVH by default frees only what lies beyond the span of a silhouette's
// border runs and skips empty views; EpvhOptions::free_outside_image comes
// closer to this rule (recon/view_cone.h). Where the two differ (an actor
// passing beside or behind a camera), the volume cross-check says so.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "core/camera.h"

namespace hullcast::recon::testing {

struct VoxelGrid {
  Eigen::Vector3d lo, hi;
  int n = 0;                    // n³ voxels
  std::vector<uint8_t> occupied;  // x fastest
  size_t count = 0;
  double voxel_volume() const {
    const Eigen::Vector3d s = (hi - lo) / n;
    return s.x() * s.y() * s.z();
  }
  double volume() const { return count * voxel_volume(); }
};

// Pinhole projection only (undistorted cameras); parallel over slices.
VoxelGrid CarveVoxels(const std::vector<Camera>& cameras, const std::vector<cv::Mat>& masks,
                      const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, int n, bool parallel = true);

}  // namespace hullcast::recon::testing
