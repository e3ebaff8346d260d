#include "tests/unit/recon/voxel_carving.h"

#include <cmath>

#include <tbb/parallel_for.h>

namespace hullcast::recon::testing {

VoxelGrid CarveVoxels(const std::vector<Camera>& cameras, const std::vector<cv::Mat>& masks,
                      const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, int n, bool parallel) {
  VoxelGrid g;
  g.lo = lo;
  g.hi = hi;
  g.n = n;
  g.occupied.assign(size_t(n) * n * n, 0);
  const Eigen::Vector3d step = (hi - lo) / n;
  std::vector<Eigen::Matrix<double, 3, 4>> P;
  for (const Camera& c : cameras) P.push_back(c.ProjectionMatrix());
  auto slice = [&](int z) {
    for (int y = 0; y < n; ++y) {
      uint8_t* row = &g.occupied[(size_t(z) * n + y) * n];
      for (int x = 0; x < n; ++x) row[x] = 1;
      for (size_t c = 0; c < cameras.size(); ++c) {
        const Eigen::Vector3d X0 = lo + Eigen::Vector3d(0.5 * step.x(), (y + 0.5) * step.y(), (z + 0.5) * step.z());
        const Eigen::Vector3d h0 = P[c] * X0.homogeneous();
        const Eigen::Vector3d hx = P[c].col(0) * step.x();
        const cv::Mat& m = masks[c];
        const int w = m.cols, ht = m.rows;
        for (int x = 0; x < n; ++x) {
          if (!row[x]) continue;
          const Eigen::Vector3d h = h0 + double(x) * hx;
          if (h.z() <= 0) continue;  // behind the camera: not seen, not carved
          const int u = int(std::lround(h.x() / h.z())), v = int(std::lround(h.y() / h.z()));
          if (u < 0 || v < 0 || u >= w || v >= ht) continue;
          if (m.ptr<uint8_t>(v)[u] <= 127) row[x] = 0;
        }
      }
    }
  };
  if (parallel) {
    tbb::parallel_for(0, n, slice);
  } else {
    for (int z = 0; z < n; ++z) slice(z);
  }
  for (uint8_t o : g.occupied) g.count += o;
  return g;
}

}  // namespace hullcast::recon::testing
