#include "tracking/segmentation_metrics.h"

#include <algorithm>
#include <map>
#include <unordered_map>

#include "tracking/point_index.h"

namespace hullcast::tracking {
namespace {
double Pairs(double n) { return 0.5 * n * (n - 1.0); }
}  // namespace

double RandIndex(const std::vector<int32_t>& labels, const std::vector<int32_t>& truth) {
  // From the contingency table: agreements = C(n,2) − Σ C(a_i,2) − Σ C(b_j,2) + 2 Σ C(n_ij,2).
  std::map<std::pair<int32_t, int32_t>, double> joint;
  std::unordered_map<int32_t, double> a, b;
  double n = 0.0;
  const size_t size = std::min(labels.size(), truth.size());
  for (size_t i = 0; i < size; ++i) {
    if (labels[i] < 0 || truth[i] < 0) continue;
    joint[{labels[i], truth[i]}] += 1.0;
    a[labels[i]] += 1.0;
    b[truth[i]] += 1.0;
    n += 1.0;
  }
  if (n < 2.0) return 1.0;
  double sa = 0.0, sb = 0.0, sj = 0.0;
  for (const auto& [k, c] : a) sa += Pairs(c);
  for (const auto& [k, c] : b) sb += Pairs(c);
  for (const auto& [k, c] : joint) sj += Pairs(c);
  const double total = Pairs(n);
  return (total - sa - sb + 2.0 * sj) / total;
}

PurityReport SegmentPurity(const std::vector<Segment>& segments, const std::vector<int32_t>& truth) {
  PurityReport out;
  double weight = 0.0;
  for (const Segment& s : segments) {
    std::unordered_map<int32_t, size_t> counts;
    size_t labelled = 0;
    for (const VertexId v : s.vertices) {
      if (v.value < truth.size() && truth[v.value] >= 0) {
        ++counts[truth[v.value]];
        ++labelled;
      }
    }
    size_t top = 0;
    for (const auto& [label, c] : counts) top = std::max(top, c);
    const double p = labelled == 0 ? 1.0 : static_cast<double>(top) / static_cast<double>(labelled);
    out.per_segment.push_back(p);
    out.mean += p;
    out.weighted += p * static_cast<double>(labelled);
    weight += static_cast<double>(labelled);
  }
  if (!segments.empty()) out.mean /= static_cast<double>(segments.size());
  out.weighted = weight > 0.0 ? out.weighted / weight : 1.0;
  return out;
}

std::vector<int32_t> TransferLabels(const std::vector<Eigen::Vector3d>& from, const std::vector<int32_t>& from_labels,
                                    const std::vector<Eigen::Vector3d>& to) {
  std::vector<int32_t> out(to.size(), -1);
  if (from.empty()) return out;
  const PointIndex index(from);
  for (size_t i = 0; i < to.size(); ++i) {
    const uint32_t j = index.Nearest(to[i]);
    out[i] = j < from_labels.size() ? from_labels[j] : -1;
  }
  return out;
}

}  // namespace hullcast::tracking
