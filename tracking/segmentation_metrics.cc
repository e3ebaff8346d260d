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

void CoherenceAccumulator::AddFrame(const std::vector<int32_t>& ids, const std::vector<int32_t>& truth) {
  std::unordered_map<int32_t, std::unordered_map<int32_t, size_t>> counts;  // id → part → vertices
  const size_t n = std::min(ids.size(), truth.size());
  for (size_t v = 0; v < n; ++v) {
    if (ids[v] < 0 || truth[v] < 0) continue;
    ++counts[ids[v]][truth[v]];
  }
  for (const auto& [id, parts] : counts) {
    int32_t best = -1;
    size_t best_n = 0, total = 0;
    for (const auto& [part, c] : parts) {
      total += c;
      if (c > best_n || (c == best_n && part < best)) best = part, best_n = c;
    }
    per_id_[id].push_back({best, total});
  }
}

size_t CoherenceAccumulator::appearances() const {
  size_t n = 0;
  for (const auto& [id, a] : per_id_) n += a.size();
  return n;
}

void CoherenceAccumulator::Tally(double* agree, double* total, bool weighted) const {
  *agree = 0.0;
  *total = 0.0;
  for (const auto& [id, apps] : per_id_) {
    std::unordered_map<int32_t, size_t> frames;
    for (const Appearance& a : apps) ++frames[a.part];
    int32_t mode = -1;
    size_t mode_n = 0;
    for (const auto& [part, c] : frames) {
      if (c > mode_n || (c == mode_n && part < mode)) mode = part, mode_n = c;
    }
    for (const Appearance& a : apps) {
      const double w = weighted ? static_cast<double>(a.vertices) : 1.0;
      *total += w;
      if (a.part == mode) *agree += w;
    }
  }
}

std::string CoherenceAccumulator::Report() const {
  std::map<int32_t, std::map<int32_t, size_t>> sorted;
  for (const auto& [id, apps] : per_id_) {
    for (const Appearance& a : apps) ++sorted[id][a.part];
  }
  std::string out;
  for (const auto& [id, parts] : sorted) {
    out += "  id " + std::to_string(id) + ":";
    for (const auto& [part, n] : parts) out += " part " + std::to_string(part) + " x" + std::to_string(n);
    out += "\n";
  }
  return out;
}

double CoherenceAccumulator::coherence() const {
  double agree = 0.0, total = 0.0;
  Tally(&agree, &total, false);
  return total > 0.0 ? agree / total : 1.0;
}

double CoherenceAccumulator::vertex_weighted() const {
  double agree = 0.0, total = 0.0;
  Tally(&agree, &total, true);
  return total > 0.0 ? agree / total : 1.0;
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
