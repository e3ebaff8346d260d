// Evaluation of a segmentation against ground-truth labels (issue 7's
// evaluation tool): the Rand index (Rand 1971) between two labellings, the
// purity of each segment, and the transfer of the simulator's per-vertex
// `part` labels to another mesh of the same shape (an EPVH hull): each vertex
// takes the label of the nearest truth vertex.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "tracking/convex_segmentation.h"

namespace hullcast::tracking {

// Share of vertex pairs on which the labellings agree (same label in both or
// different in both). Vertices labelled < 0 in either are left out. 1 for
// fewer than two vertices.
double RandIndex(const std::vector<int32_t>& labels, const std::vector<int32_t>& truth);

struct PurityReport {
  std::vector<double> per_segment;  // share of a segment's vertices with its most common true label
  double mean = 0.0;                // over segments
  double weighted = 0.0;            // over segments, weighted by their size
};
// Purity of (possibly overlapping) segments; truth labels < 0 are ignored.
PurityReport SegmentPurity(const std::vector<Segment>& segments, const std::vector<int32_t>& truth);

// Label of the nearest `from` position for every `to` position.
std::vector<int32_t> TransferLabels(const std::vector<Eigen::Vector3d>& from, const std::vector<int32_t>& from_labels,
                                    const std::vector<Eigen::Vector3d>& to);

}  // namespace hullcast::tracking
