// A kd-tree over 3D points (nanoflann): nearest neighbour, k nearest and radius
// queries used by the medial graph (§2.4.1), the bridge test (§2.5.1) and, later,
// ICP (§3.3).
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Core>

namespace hullcast::tracking {

class PointIndex {
 public:
  // Keeps a reference to `points`: they must outlive the index and not change.
  explicit PointIndex(const std::vector<Eigen::Vector3d>& points);
  ~PointIndex();
  PointIndex(PointIndex&&) noexcept;
  PointIndex& operator=(PointIndex&&) noexcept;

  size_t size() const;
  // Index of the nearest point (or UINT32_MAX when empty); *distance_sq if given.
  uint32_t Nearest(const Eigen::Vector3d& query, double* distance_sq = nullptr) const;
  // Index of the nearest point if its squared distance is at most
  // `max_distance_sq` (UINT32_MAX otherwise; *distance_sq then unchanged
  // infinity). The same point as Nearest() when one is that close, found
  // faster: the search prunes every cell farther than the bound, which is
  // what the tracker's ε tests need (lost points, cover memberships, ICP
  // pairs within the rejection distance).
  uint32_t NearestWithin(const Eigen::Vector3d& query, double max_distance_sq, double* distance_sq = nullptr) const;
  // Up to k nearest points, nearest first.
  void Knn(const Eigen::Vector3d& query, size_t k, std::vector<uint32_t>& indices,
           std::vector<double>& distances_sq) const;
  // Every point within `radius` (unsorted).
  void Radius(const Eigen::Vector3d& query, double radius, std::vector<uint32_t>& indices) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace hullcast::tracking
