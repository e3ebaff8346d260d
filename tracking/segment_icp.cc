#include "tracking/segment_icp.h"

#include <cmath>

#include <Eigen/Geometry>

namespace hullcast::tracking {

Status IcpOptions::Validate() const {
  if (max_iterations < 1) return InvalidArgumentError("icp: max_iterations must be >= 1");
  if (!(min_normal_cosine >= -1.0 && min_normal_cosine <= 1.0)) {
    return InvalidArgumentError("icp: min_normal_cosine must be in [-1, 1]");
  }
  if (!(max_pair_distance >= 0.0)) return InvalidArgumentError("icp: max_pair_distance must be >= 0");
  if (!(tolerance > 0.0)) return InvalidArgumentError("icp: tolerance must be > 0");
  if (min_pairs < 3) return InvalidArgumentError("icp: min_pairs must be >= 3");
  return Status::Ok();
}

Result<IcpResult> AlignSegment(const std::vector<Eigen::Vector3d>& source,
                               const std::vector<Eigen::Vector3d>& source_normals,
                               const std::vector<Eigen::Vector3d>& target,
                               const std::vector<Eigen::Vector3d>& target_normals, const PointIndex& target_index,
                               const Rigid3d& initial, const IcpOptions& options) {
  HC_RETURN_IF_ERROR(options.Validate());
  if (source.size() != source_normals.size() || target.size() != target_normals.size() ||
      target_index.size() != target.size()) {
    return InvalidArgumentError("icp: points and normals differ in size");
  }
  IcpResult out;
  out.target_from_source = initial;
  Eigen::Matrix3Xd src(3, source.size()), dst(3, source.size());
  const double max_d2 = options.max_pair_distance > 0.0 ? options.max_pair_distance * options.max_pair_distance
                                                        : std::numeric_limits<double>::infinity();
  for (int it = 0; it < options.max_iterations; ++it) {
    const Rigid3d& T = out.target_from_source;
    size_t n = 0;
    double sum2 = 0.0;
    for (size_t i = 0; i < source.size(); ++i) {
      const Eigen::Vector3d p = T * source[i];
      double d2 = 0.0;
      const uint32_t j = target_index.Nearest(p, &d2);
      if (j >= target.size() || d2 > max_d2) continue;
      if ((T.rotation * source_normals[i]).dot(target_normals[j]) < options.min_normal_cosine) continue;
      src.col(static_cast<long>(n)) = p;
      dst.col(static_cast<long>(n)) = target[j];
      sum2 += d2;
      ++n;
    }
    out.pairs = n;
    out.iterations = it + 1;
    if (n < options.min_pairs) {
      return FailedPreconditionError("icp: only " + std::to_string(n) + " pairs accepted");
    }
    out.rms = std::sqrt(sum2 / static_cast<double>(n));
    // Least-squares rigid step (Umeyama 1991, no scaling) on the accepted pairs.
    const Eigen::Matrix4d step = Eigen::umeyama(src.leftCols(static_cast<long>(n)), dst.leftCols(static_cast<long>(n)), false);
    Rigid3d delta;
    delta.rotation = step.topLeftCorner<3, 3>();
    delta.translation = step.topRightCorner<3, 1>();
    out.target_from_source = delta * out.target_from_source;
    const double angle = Eigen::AngleAxisd(delta.rotation).angle();
    if (delta.translation.norm() < options.tolerance && angle < options.tolerance) {
      out.converged = true;
      break;
    }
  }
  return out;
}

std::vector<uint8_t> LostPoints(const std::vector<Eigen::Vector3d>& source, const Rigid3d& transform,
                                const PointIndex& target_index, double epsilon) {
  std::vector<uint8_t> lost(source.size(), 0);
  for (size_t i = 0; i < source.size(); ++i) {
    double d2 = 0.0;
    target_index.Nearest(transform * source[i], &d2);
    lost[i] = d2 > epsilon * epsilon ? 1 : 0;
  }
  return lost;
}

}  // namespace hullcast::tracking
