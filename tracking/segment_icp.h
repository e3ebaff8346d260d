// Rigid registration of one segment to another frame's mesh (§3.3.1): ICP
// (Besl & McKay 1992) with kd-tree closest points, rejecting pairs whose
// normals disagree (Pulli 1997), that lie too far apart, or whose shape
// diameter or geodesic eccentricity disagree (the thesis, after Shapira et
// al. 2008: closest points alone slide a hand onto the belly it touches);
// afterwards the
// points farther than ε from the target are *lost* in that frame (§3.3.2,
// equation 3.2). First piece of the temporal part of issue 7.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "core/rigid3.h"
#include "core/status.h"
#include "tracking/point_index.h"

namespace hullcast::tracking {

struct IcpOptions {
  int max_iterations = 30;
  // Pairs with normals more than acos(min_normal_cosine) apart are rejected.
  double min_normal_cosine = 0.5;
  // Pairs farther apart than this are rejected (metres; 0 = no limit).
  double max_pair_distance = 0.0;
  // Stop when the transform changes by less than this (metres / radians).
  double tolerance = 1e-6;
  // Fewer accepted pairs than this → the registration fails.
  size_t min_pairs = 6;
  // Feature rejection (only with an IcpFeatures argument): a pair whose shape
  // diameters differ by more than this factor (larger / smaller) is rejected;
  // 0 = no diameter test. A forearm (≈ 8 cm) against the torso (≈ 30 cm) is a
  // factor of 4; EPVH hulls make single-ray diameters noisy, hence the slack.
  double max_diameter_ratio = 2.0;
  // A pair whose normalised eccentricities (0..1) differ by more than this is
  // rejected; >= 1 = no eccentricity test.
  double max_eccentricity_difference = 0.3;
  Status Validate() const;
};

class FrameGeometry;  // tracking/frame_features.h

// Per-source-point features for the rejection tests (NaN = unknown: never
// rejects) and the target frame's features.
struct IcpFeatures {
  const std::vector<float>* source_diameter = nullptr;
  const std::vector<float>* source_eccentricity = nullptr;
  const FrameGeometry* target = nullptr;
};

struct IcpResult {
  Rigid3d target_from_source;  // maps the segment's points into the target frame
  double rms = 0.0;            // over accepted pairs of the last iteration
  size_t pairs = 0;            // accepted pairs of the last iteration
  size_t feature_rejected = 0; // pairs of the last iteration rejected by diameter or eccentricity
  int iterations = 0;
  bool converged = false;
};

// Aligns `source` points (with unit normals) to `target` points (with unit
// normals; `target_index` built on `target`), starting from `initial`.
Result<IcpResult> AlignSegment(const std::vector<Eigen::Vector3d>& source,
                               const std::vector<Eigen::Vector3d>& source_normals,
                               const std::vector<Eigen::Vector3d>& target,
                               const std::vector<Eigen::Vector3d>& target_normals, const PointIndex& target_index,
                               const Rigid3d& initial, const IcpOptions& options,
                               const IcpFeatures* features = nullptr);

// `t` with its rotation replaced by the nearest proper rotation.
Rigid3d Orthonormalized(const Rigid3d& t);

// Flags (1) the source points that `transform` carries farther than `epsilon`
// from every target point: the points lost in that frame (equation 3.2).
std::vector<uint8_t> LostPoints(const std::vector<Eigen::Vector3d>& source, const Rigid3d& transform,
                                const PointIndex& target_index, double epsilon);

}  // namespace hullcast::tracking
