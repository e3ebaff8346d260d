#include "tracking/visible_volume.h"

#include <algorithm>
#include <cstdint>
#include <cmath>
#include <limits>
#include <queue>
#include <utility>

namespace hullcast::tracking {

Status VisibleVolumeOptions::Validate() const {
  if (!(max_blocked_fraction >= 0.0 && max_blocked_fraction < 1.0)) {
    return InvalidArgumentError("visible volume: max_blocked_fraction must be in [0, 1)");
  }
  return Status::Ok();
}

VisibilityOracle::VisibilityOracle(const TriangleMesh& mesh, const RayScene& scene, double margin)
    : mesh_(mesh), scene_(scene), margin_(margin) {
  SetViewpoint(viewpoint_);
}

void VisibilityOracle::SetViewpoint(const Eigen::Vector3d& viewpoint) {
  viewpoint_ = viewpoint;
  // Linear search: a frame has a few hundred viewpoints at most and this runs
  // once per visible volume, against thousands of ring tests per volume.
  for (ViewState& v : cache_) {
    if (v.viewpoint == viewpoint) {
      state_ = &v.state;
      node_answers_ = &v.node_answers;
      ++reused_;
      return;
    }
  }
  const size_t n = mesh_.num_vertices();
  if ((cache_.size() + 1) * std::max<size_t>(n, 1) > kMaxCacheBytes) cache_.clear();
  cache_.push_back({viewpoint, std::vector<uint8_t>(n, kUnknown), {}});
  state_ = &cache_.back().state;
  node_answers_ = &cache_.back().node_answers;
}

size_t VisibilityOracle::CountBlockedNode(uint32_t node, const std::vector<uint32_t>& ring, size_t enough) {
  auto& answers = *node_answers_;
  if (answers.size() <= node) answers.resize(static_cast<size_t>(node) + 1, {-1, -1});
  const int64_t e = enough == SIZE_MAX ? -1 : static_cast<int64_t>(enough);
  if (answers[node].second >= 0 && answers[node].first == e) return static_cast<size_t>(answers[node].second);
  const size_t count = CountBlocked(ring, enough);
  answers[node] = {e, static_cast<int64_t>(count)};
  return count;
}

bool VisibilityOracle::Blocked(uint32_t vertex) {
  uint8_t& s = (*state_)[vertex];
  if (s == kUnknown) {
    s = scene_.Occluded(viewpoint_, mesh_.positions[vertex], margin_) ? kHidden : kVisible;
    ++rays_;
  }
  return s == kHidden;
}

size_t VisibilityOracle::CountBlocked(const std::vector<uint32_t>& ring, size_t enough) {
  std::vector<uint8_t>& state = *state_;
  pending_.clear();
  targets_.clear();
  size_t known = 0;
  for (uint32_t v : ring) {
    if (state[v] == kUnknown) {
      pending_.push_back(v);
      targets_.push_back(mesh_.positions[v]);
    } else {
      known += state[v] == kHidden ? 1 : 0;
    }
  }
  if (known > enough || pending_.empty()) return known;
  // Rays go out in chunks, and the rest are not cast once more than `enough`
  // are hidden: the caller's answer (occluded) is then settled. Half the rays
  // of a frame were cast for nodes found occluded, most of them after the
  // answer was known. The vertices left untested stay unknown in the cache.
  constexpr size_t kChunk = 8;
  for (size_t begin = 0; begin < pending_.size(); begin += kChunk) {
    const size_t end = std::min(pending_.size(), begin + kChunk);
    chunk_.assign(targets_.begin() + static_cast<std::ptrdiff_t>(begin),
                  targets_.begin() + static_cast<std::ptrdiff_t>(end));
    scene_.OccludedBatch(viewpoint_, chunk_, margin_, result_);
    for (size_t i = begin; i < end; ++i) {
      const bool hidden = result_[i - begin] != 0;
      state[pending_[i]] = hidden ? kHidden : kVisible;
      known += hidden ? 1 : 0;
    }
    rays_ += end - begin;
    if (known > enough) break;
  }
  return known;
}

double ApproximateDiameter(const std::vector<Eigen::Vector3d>& positions, const std::vector<uint32_t>& vertices) {
  if (vertices.size() < 2) return 0.0;
  auto farthest = [&](const Eigen::Vector3d& from) {
    double best = -1.0;
    uint32_t arg = vertices[0];
    for (uint32_t v : vertices) {
      const double d = (positions[v] - from).squaredNorm();
      if (d > best) {
        best = d;
        arg = v;
      }
    }
    return std::make_pair(arg, std::sqrt(best));
  };
  const uint32_t a = farthest(positions[vertices[0]]).first;
  return farthest(positions[a]).second;
}

VisibleVolume ComputeVisibleVolume(const MedialGraph& graph, const TriangleMesh& mesh, VisibilityOracle& oracle,
                                   uint32_t viewpoint, const std::vector<uint8_t>* allowed,
                                   const VisibleVolumeOptions& options) {
  const size_t n = graph.num_nodes();
  VisibleVolume vv;
  vv.viewpoint = viewpoint;
  vv.distance.assign(n, std::numeric_limits<double>::infinity());
  if (viewpoint >= n) return vv;
  oracle.SetViewpoint(graph.nodes[viewpoint]);

  // Dijkstra that expands only from members: a node is tested when it is
  // settled (its shortest path through visible nodes is final); an occluded
  // node is not expanded, which chops its branch of the medial tree.
  std::vector<uint32_t> parent(n, UINT32_MAX);
  std::vector<uint8_t> settled(n, 0), has_occluded_child(n, 0);
  using Item = std::pair<double, uint32_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
  vv.distance[viewpoint] = 0.0;
  queue.emplace(0.0, viewpoint);
  std::vector<uint32_t> surface;
  thread_local std::vector<uint32_t> mark;
  thread_local uint32_t gen = 0;
  if (mark.size() < mesh.num_vertices()) mark.assign(mesh.num_vertices(), 0);
  if (++gen == 0) {
    std::fill(mark.begin(), mark.end(), 0);
    gen = 1;
  }
  while (!queue.empty()) {
    const auto [d, x] = queue.top();
    queue.pop();
    if (settled[x] || d > vv.distance[x]) continue;
    settled[x] = 1;
    if (x != viewpoint) {
      const auto& ring = graph.rings[x];
      const double allowed_hidden = options.max_blocked_fraction * static_cast<double>(ring.size());
      const size_t hidden = oracle.CountBlockedNode(x, ring, static_cast<size_t>(std::floor(allowed_hidden)));
      if (static_cast<double>(hidden) > allowed_hidden) {
        ++vv.occluded;
        vv.distance[x] = std::numeric_limits<double>::infinity();
        if (parent[x] != UINT32_MAX) has_occluded_child[parent[x]] = 1;
        continue;
      }
    }
    vv.nodes.push_back(x);
    // Rings overlap heavily: de-duplicate with marks rather than a sort.
    for (uint32_t v : graph.rings[x]) {
      if (mark[v] != gen) {
        mark[v] = gen;
        surface.push_back(v);
      }
    }
    for (uint32_t e = graph.offsets[x]; e < graph.offsets[x + 1]; ++e) {
      const uint32_t y = graph.targets[e];
      if (settled[y] || (allowed && !(*allowed)[y])) continue;
      const double nd = d + graph.lengths[e];
      if (nd < vv.distance[y]) {
        vv.distance[y] = nd;
        parent[y] = x;
        queue.emplace(nd, y);
      }
    }
  }
  // Tentative distances of never-settled nodes are not part of the volume.
  for (uint32_t i = 0; i < n; ++i) {
    if (!settled[i]) vv.distance[i] = std::numeric_limits<double>::infinity();
  }
  for (uint32_t x : vv.nodes) {
    if (has_occluded_child[x]) vv.occluding_tips.push_back(x);
  }
  vv.surface = std::move(surface);
  vv.extent = ApproximateDiameter(mesh.positions, vv.surface);
  return vv;
}

}  // namespace hullcast::tracking
