#include "tracking/frame_matching.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <tuple>
#include <unordered_map>

#include "tracking/point_index.h"

namespace hullcast::tracking {

Status OverlapMatchOptions::Validate() const {
  if (!(min_overlap >= 0.0 && min_overlap <= 1.0)) return InvalidArgumentError("overlap match: min_overlap not in [0,1]");
  return Status::Ok();
}

std::vector<int32_t> OverlapIdMatcher::Match(const std::vector<Eigen::Vector3d>& positions,
                                             const std::vector<int32_t>& labels) {
  const size_t n = std::min(positions.size(), labels.size());
  std::vector<int32_t> out(positions.size(), -1);
  std::unordered_map<int32_t, size_t> label_size;
  std::map<std::pair<int32_t, int32_t>, size_t> joint;  // (label, previous id) → vertices
  {
    std::unique_ptr<PointIndex> prev;
    if (!prev_positions_.empty()) prev = std::make_unique<PointIndex>(prev_positions_);
    for (size_t v = 0; v < n; ++v) {
      if (labels[v] < 0) continue;
      ++label_size[labels[v]];
      if (!prev) continue;
      const uint32_t j = prev->Nearest(positions[v]);
      if (j < prev_ids_.size() && prev_ids_[j] >= 0) ++joint[{labels[v], prev_ids_[j]}];
    }
  }
  // Greedy one-to-one assignment, largest overlap first.
  std::vector<std::tuple<size_t, int32_t, int32_t>> pairs;  // (count, label, id)
  for (const auto& [key, count] : joint) pairs.emplace_back(count, key.first, key.second);
  std::sort(pairs.begin(), pairs.end(), [](const auto& a, const auto& b) {
    if (std::get<0>(a) != std::get<0>(b)) return std::get<0>(a) > std::get<0>(b);
    return std::make_pair(std::get<1>(a), std::get<2>(a)) < std::make_pair(std::get<1>(b), std::get<2>(b));
  });
  std::unordered_map<int32_t, int32_t> id_of_label;
  std::unordered_map<int32_t, bool> id_used;
  for (const auto& [count, label, id] : pairs) {
    if (id_of_label.count(label) || id_used.count(id)) continue;
    if (static_cast<double>(count) < options_.min_overlap * static_cast<double>(label_size[label])) continue;
    id_of_label[label] = id;
    id_used[id] = true;
  }
  // New ids in label order (deterministic).
  std::vector<int32_t> fresh;
  for (const auto& [label, size] : label_size) {
    if (!id_of_label.count(label)) fresh.push_back(label);
  }
  std::sort(fresh.begin(), fresh.end());
  for (const int32_t label : fresh) id_of_label[label] = next_id_++;
  for (size_t v = 0; v < n; ++v) {
    if (labels[v] >= 0) out[v] = id_of_label[labels[v]];
  }
  prev_positions_.assign(positions.begin(), positions.begin() + static_cast<long>(n));
  prev_ids_.assign(out.begin(), out.begin() + static_cast<long>(n));
  return out;
}

}  // namespace hullcast::tracking
