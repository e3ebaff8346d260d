// Voxel carving (space carving without photo-consistency): the independent
// baseline the EPVH tests compare volumes with and the benchmark compares speed
// with (issue 4: "an independent voxel-carving reconstruction, tests/ or bench/
// only"). A voxel is kept when its centre projects inside every mask that sees
// it; views in which the centre falls outside the image do not carve it, which
// matches EPVH's treatment of objects cut by the image border.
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
