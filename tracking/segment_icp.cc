#include "tracking/segment_icp.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>
#include <Eigen/SVD>

#include "tracking/frame_features.h"

namespace hullcast::tracking {
namespace {

// The rotation nearest to `m` (polar decomposition by SVD, det +1). Poses are
// composed frame after frame (constant-velocity prediction, ICP steps), and
// a rotation that drifts off orthonormal makes Rigid3d::Inverse (a
// transpose) wrong: seed-coordinate points then no longer map back onto the
// vertices they were taken from.
Eigen::Matrix3d NearestRotation(const Eigen::Matrix3d& m) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0.0) d(2, 2) = -1.0;
  return svd.matrixU() * d * svd.matrixV().transpose();
}

}  // namespace

Rigid3d Orthonormalized(const Rigid3d& t) { return {NearestRotation(t.rotation), t.translation}; }

Status IcpOptions::Validate() const {
  if (max_iterations < 1) return InvalidArgumentError("icp: max_iterations must be >= 1");
  if (!(min_normal_cosine >= -1.0 && min_normal_cosine <= 1.0)) {
    return InvalidArgumentError("icp: min_normal_cosine must be in [-1, 1]");
  }
  if (!(max_pair_distance >= 0.0)) return InvalidArgumentError("icp: max_pair_distance must be >= 0");
  if (!(tolerance > 0.0)) return InvalidArgumentError("icp: tolerance must be > 0");
  if (min_pairs < 3) return InvalidArgumentError("icp: min_pairs must be >= 3");
  if (!(max_diameter_ratio == 0.0 || max_diameter_ratio >= 1.0)) {
    return InvalidArgumentError("icp: max_diameter_ratio must be 0 (off) or >= 1");
  }
  if (!(max_eccentricity_difference >= 0.0)) return InvalidArgumentError("icp: max_eccentricity_difference must be >= 0");
  return Status::Ok();
}

Result<IcpResult> AlignSegment(const std::vector<Eigen::Vector3d>& source,
                               const std::vector<Eigen::Vector3d>& source_normals,
                               const std::vector<Eigen::Vector3d>& target,
                               const std::vector<Eigen::Vector3d>& target_normals, const PointIndex& target_index,
                               const Rigid3d& initial, const IcpOptions& options, const IcpFeatures* features) {
  HC_RETURN_IF_ERROR(options.Validate());
  if (source.size() != source_normals.size() || target.size() != target_normals.size() ||
      target_index.size() != target.size()) {
    return InvalidArgumentError("icp: points and normals differ in size");
  }
  const std::vector<float>* src_diam = nullptr;
  const std::vector<float>* src_ecc = nullptr;
  const FrameGeometry* tgt = nullptr;
  if (features && features->target) {
    tgt = features->target;
    if (tgt->size() != target.size()) return InvalidArgumentError("icp: target features are of another frame");
    if (options.max_diameter_ratio > 0.0 && features->source_diameter) src_diam = features->source_diameter;
    if (options.max_eccentricity_difference < 1.0 && features->source_eccentricity) {
      src_ecc = features->source_eccentricity;
    }
    if ((src_diam && src_diam->size() != source.size()) || (src_ecc && src_ecc->size() != source.size())) {
      return InvalidArgumentError("icp: source features differ in size from the points");
    }
  }
  // NaN on either side (unknown) never rejects: the comparisons are false.
  auto feature_mismatch = [&](size_t i, uint32_t j) {
    if (src_diam) {
      const float a = (*src_diam)[i];
      if (a > 0.0f) {
        const float b = tgt->Diameter(j);
        if (b > 0.0f && std::max(a, b) > static_cast<float>(options.max_diameter_ratio) * std::min(a, b)) return true;
      }
    }
    if (src_ecc) {
      const float a = (*src_ecc)[i], b = tgt->Eccentricity(j);
      if (std::abs(a - b) > static_cast<float>(options.max_eccentricity_difference)) return true;
    }
    return false;
  };
  IcpResult out;
  out.target_from_source = Orthonormalized(initial);
  Eigen::Matrix3Xd src(3, source.size()), dst(3, source.size());
  const double max_d2 = options.max_pair_distance > 0.0 ? options.max_pair_distance * options.max_pair_distance
                                                        : std::numeric_limits<double>::infinity();
  // Each point's closest target point of the previous iteration: the steps
  // are small, so the distance to it bounds this iteration's search and the
  // kd-tree prunes more cells (the same closest point is found).
  std::vector<uint32_t> previous(source.size(), UINT32_MAX);
  for (int it = 0; it < options.max_iterations; ++it) {
    const Rigid3d& T = out.target_from_source;
    size_t n = 0, rejected = 0;
    double sum2 = 0.0;
    for (size_t i = 0; i < source.size(); ++i) {
      const Eigen::Vector3d p = T * source[i];
      double d2 = 0.0;
      double bound = max_d2;
      if (previous[i] < target.size()) bound = std::min(bound, (p - target[previous[i]]).squaredNorm());
      const uint32_t j = std::isfinite(bound) ? target_index.NearestWithin(p, bound, &d2) : target_index.Nearest(p, &d2);
      previous[i] = j;
      if (j >= target.size() || d2 > max_d2) continue;
      if ((T.rotation * source_normals[i]).dot(target_normals[j]) < options.min_normal_cosine) continue;
      if (tgt && feature_mismatch(i, j)) {
        ++rejected;
        continue;
      }
      src.col(static_cast<long>(n)) = p;
      dst.col(static_cast<long>(n)) = target[j];
      sum2 += d2;
      ++n;
    }
    out.pairs = n;
    out.feature_rejected = rejected;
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
    out.target_from_source = Orthonormalized(delta * out.target_from_source);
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
    lost[i] = target_index.NearestWithin(transform * source[i], epsilon * epsilon, &d2) == UINT32_MAX ? 1 : 0;
  }
  return lost;
}

}  // namespace hullcast::tracking
