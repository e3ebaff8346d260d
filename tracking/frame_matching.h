// The per-frame baseline of issue 7's evaluation: segment every frame on its
// own (§2) and carry ids from frame to frame by overlap — each new segment
// takes the id of the previous frame's segment it overlaps most (vertices of
// the new frame take the id of the nearest vertex of the previous one), one
// new segment per old id, the rest get new ids. This is what a tracker
// without the temporal model of §3 can do; the ε-cover is measured against it.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "core/status.h"

namespace hullcast::tracking {

struct OverlapMatchOptions {
  // A new segment keeps an old id only when at least this share of its
  // vertices were that id in the previous frame.
  double min_overlap = 0.3;
  Status Validate() const;
};

class OverlapIdMatcher {
 public:
  explicit OverlapIdMatcher(const OverlapMatchOptions& options = {}) : options_(options) {}
  // `labels`: per vertex the frame's own segment label (< 0 = none). Returns
  // per vertex the carried id (-1 where the label is < 0).
  std::vector<int32_t> Match(const std::vector<Eigen::Vector3d>& positions, const std::vector<int32_t>& labels);
  int32_t ids_issued() const { return next_id_; }

 private:
  OverlapMatchOptions options_;
  std::vector<Eigen::Vector3d> prev_positions_;
  std::vector<int32_t> prev_ids_;
  int32_t next_id_ = 0;
};

}  // namespace hullcast::tracking
