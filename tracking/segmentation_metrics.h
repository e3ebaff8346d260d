// Evaluation of a segmentation against ground-truth labels (issue 7's
// evaluation tool): the Rand index (Rand 1971) between two labellings, the
// purity of each segment, and the transfer of the simulator's per-vertex
// `part` labels to another mesh of the same shape (an EPVH hull): each vertex
// takes the label of the nearest truth vertex.
#pragma once

#include <cstdint>
#include <string>
#include <unordered_map>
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

// Temporal coherence of segment ids (issue 7): a segment id "maps to" the
// true part most of its vertices have in a frame; its coherence is the share
// of the frames it appears in where it maps to its most frequent part. The
// overall figure counts every (segment, frame) appearance once (the share of
// all appearances that agree with their segment's part); `vertex_weighted`
// weights each appearance by the segment's vertex count in that frame.
class CoherenceAccumulator {
 public:
  // One frame: per vertex segment id (< 0 = none) and true label (< 0 = none).
  void AddFrame(const std::vector<int32_t>& ids, const std::vector<int32_t>& truth);
  double coherence() const;
  double vertex_weighted() const;
  size_t segments() const { return per_id_.size(); }
  size_t appearances() const;
  // One line per segment id: its frames and, per true part, in how many it mapped there.
  std::string Report() const;

 private:
  struct Appearance {
    int32_t part;
    size_t vertices;
  };
  std::unordered_map<int32_t, std::vector<Appearance>> per_id_;
  void Tally(double* agree, double* total, bool weighted) const;
};

// Label of the nearest `from` position for every `to` position.
std::vector<int32_t> TransferLabels(const std::vector<Eigen::Vector3d>& from, const std::vector<int32_t>& from_labels,
                                    const std::vector<Eigen::Vector3d>& to);

}  // namespace hullcast::tracking
