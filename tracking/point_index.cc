#include "tracking/point_index.h"

#include <cmath>
#include <limits>

#include <nanoflann.hpp>

namespace hullcast::tracking {
namespace {

struct CloudAdaptor {
  const std::vector<Eigen::Vector3d>* points;
  size_t kdtree_get_point_count() const { return points->size(); }
  double kdtree_get_pt(size_t i, size_t d) const { return (*points)[i][static_cast<int>(d)]; }
  template <class Bbox>
  bool kdtree_get_bbox(Bbox&) const { return false; }
};

using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, CloudAdaptor>,
                                                 CloudAdaptor, 3, uint32_t>;

}  // namespace

struct PointIndex::Impl {
  explicit Impl(const std::vector<Eigen::Vector3d>& points)
      : adaptor{&points}, tree(3, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(10)) {
    tree.buildIndex();
  }
  CloudAdaptor adaptor;
  Tree tree;
};

PointIndex::PointIndex(const std::vector<Eigen::Vector3d>& points) : impl_(std::make_unique<Impl>(points)) {}
PointIndex::~PointIndex() = default;
PointIndex::PointIndex(PointIndex&&) noexcept = default;
PointIndex& PointIndex::operator=(PointIndex&&) noexcept = default;

size_t PointIndex::size() const { return impl_->adaptor.points->size(); }

uint32_t PointIndex::Nearest(const Eigen::Vector3d& query, double* distance_sq) const {
  if (size() == 0) {
    if (distance_sq) *distance_sq = std::numeric_limits<double>::infinity();
    return std::numeric_limits<uint32_t>::max();
  }
  uint32_t index = 0;
  double d2 = 0.0;
  impl_->tree.knnSearch(query.data(), 1, &index, &d2);
  if (distance_sq) *distance_sq = d2;
  return index;
}

uint32_t PointIndex::NearestWithin(const Eigen::Vector3d& query, double max_distance_sq, double* distance_sq) const {
  constexpr uint32_t kNone = std::numeric_limits<uint32_t>::max();
  if (distance_sq) *distance_sq = std::numeric_limits<double>::infinity();
  if (size() == 0 || !(max_distance_sq >= 0.0)) return kNone;
  uint32_t index = kNone;
  double d2 = 0.0;
  nanoflann::KNNResultSet<double, uint32_t> result(1);
  result.init(&index, &d2);
  // The result set's worst distance is the search bound: start it at the
  // limit (just above, so a point exactly at the limit is still found).
  d2 = std::nextafter(max_distance_sq, std::numeric_limits<double>::infinity());
  impl_->tree.findNeighbors(result, query.data(), nanoflann::SearchParams());
  if (result.size() == 0) return kNone;
  if (distance_sq) *distance_sq = d2;
  return index;
}

void PointIndex::Knn(const Eigen::Vector3d& query, size_t k, std::vector<uint32_t>& indices,
                     std::vector<double>& distances_sq) const {
  indices.resize(k);
  distances_sq.resize(k);
  const size_t found = k == 0 ? 0 : impl_->tree.knnSearch(query.data(), k, indices.data(), distances_sq.data());
  indices.resize(found);
  distances_sq.resize(found);
}

void PointIndex::Radius(const Eigen::Vector3d& query, double radius, std::vector<uint32_t>& indices) const {
  indices.clear();
  if (size() == 0) return;
  // The L2 adaptor works in squared distances, the radius included.
  // Thread-local scratch keeps concurrent queries on one index safe.
  thread_local std::vector<std::pair<uint32_t, double>> scratch;
  impl_->tree.radiusSearch(query.data(), radius * radius, scratch, nanoflann::SearchParams(32, 0.f, false));
  indices.reserve(scratch.size());
  for (const auto& [i, d2] : scratch) indices.push_back(i);
}

}  // namespace hullcast::tracking
