#include "tracking/tracker.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <numeric>
#include <optional>
#include <sstream>
#include <unordered_map>

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>

#include "core/clock.h"
#include "tracking/point_index.h"

namespace hullcast::tracking {

IcpOptions DefaultTrackerIcp() {
  IcpOptions o;
  o.max_iterations = 8;
  // 0.2 mm / 0.2 mrad per step: two orders below ε, so stopping there changes
  // no lost point or cover decision, and a still part stops after one step.
  o.tolerance = 2e-4;
  return o;
}

Status TrackerOptions::Validate() const {
  HC_RETURN_IF_ERROR(segmentation.Validate());
  HC_RETURN_IF_ERROR(icp.Validate());
  HC_RETURN_IF_ERROR(features.Validate());
  auto share = [](double v) { return std::isfinite(v) && v >= 0.0 && v <= 1.0; };
  if (!std::isfinite(epsilon) || epsilon < 0.0) return InvalidArgumentError("tracker: epsilon must be >= 0");
  if (!std::isfinite(max_pair_epsilons) || max_pair_epsilons <= 0.0) {
    return InvalidArgumentError("tracker: max_pair_epsilons must be > 0");
  }
  if (icp_points_per_segment < icp.min_pairs) {
    return InvalidArgumentError("tracker: icp_points_per_segment must be >= icp.min_pairs");
  }
  if (max_points_per_segment < icp_points_per_segment) {
    return InvalidArgumentError("tracker: max_points_per_segment must be >= icp_points_per_segment");
  }
  if (window_frames < 1 || window_frames > 32) return InvalidArgumentError("tracker: window_frames must be in [1, 32]");
  if (!share(prune_lost_share) || prune_lost_share == 0.0) {
    return InvalidArgumentError("tracker: prune_lost_share must be in (0, 1]");
  }
  if (region_min_vertices < 1) return InvalidArgumentError("tracker: region_min_vertices must be >= 1");
  if (!share(candidate_repeat_overlap)) return InvalidArgumentError("tracker: candidate_repeat_overlap not in [0,1]");
  if (!share(repeat_overlap)) return InvalidArgumentError("tracker: repeat_overlap not in [0,1]");
  if (!std::isfinite(adopt_epsilons) || adopt_epsilons < 0.0) {
    return InvalidArgumentError("tracker: adopt_epsilons must be >= 0");
  }
  if (!share(retire_reliability)) return InvalidArgumentError("tracker: retire_reliability not in [0,1]");
  if (retire_after_frames < 1) return InvalidArgumentError("tracker: retire_after_frames must be >= 1");
  if (refresh_frames < 0) return InvalidArgumentError("tracker: refresh_frames must be >= 0");
  if (!share(refresh_match_overlap)) return InvalidArgumentError("tracker: refresh_match_overlap not in [0,1]");
  if (!share(refresh_keep_contained)) return InvalidArgumentError("tracker: refresh_keep_contained not in [0,1]");
  if (!share(refresh_overlay_keep)) return InvalidArgumentError("tracker: refresh_overlay_keep not in [0,1]");
  if (!share(refresh_overlay_new)) return InvalidArgumentError("tracker: refresh_overlay_new not in [0,1]");
  if (!share(refresh_mutual_overlap)) return InvalidArgumentError("tracker: refresh_mutual_overlap not in [0,1]");
  if (refresh_retire_after < 1) return InvalidArgumentError("tracker: refresh_retire_after must be >= 1");
  if (min_vertices < 4 || min_faces < 4) return InvalidArgumentError("tracker: min_vertices and min_faces must be >= 4");
  return Status();
}

std::string TrackerSummary::ToString() const {
  std::ostringstream o;
  o << "frame " << frame_id.value << ": " << vertices << " vertices, " << live_segments << " segments (+"
    << new_segments << " new";
  if (patch_segments) o << " of which " << patch_segments << " patches";
  o << ", -" << retired_segments << " retired";
  if (repetitions_retired) o << " of which " << repetitions_retired << " repetitions";
  o << "), uncovered " << uncovered_before << " -> " << uncovered_vertices << ", adopted " << adopted_vertices
 << ", pruned " << pruned_points << ", refreshed " << refreshed_segments << ", overlaps " << overlaps << (resegmented ? ", resegmented" : "")
    << (degenerate ? ", degenerate" : "") << ", icp failures " << icp_failures << ", feature-rejected pairs "
    << feature_rejected_pairs << ", eps " << epsilon << ", ms features " << ms_features << " icp " << ms_icp
    << " cover " << ms_cover << " segment " << ms_segment << " total " << ms_total;
  for (const auto& w : warnings) o << "; warning: " << w;
  return o.str();
}

namespace {

double Ms(const Stopwatch& w) { return w.ElapsedMs(); }

// Evenly spaced subset of `ids` of at most `max_count` entries.
template <typename T>
std::vector<T> Subsample(const std::vector<T>& ids, size_t max_count) {
  if (ids.size() <= max_count) return ids;
  std::vector<T> out;
  out.reserve(max_count);
  const double step = static_cast<double>(ids.size()) / static_cast<double>(max_count);
  for (size_t i = 0; i < max_count; ++i) out.push_back(ids[static_cast<size_t>(static_cast<double>(i) * step)]);
  return out;
}

// Depth-first flood fill on the mesh graph: calls fn(piece) for every
// connected piece of the vertices with in(v), where neighbours u, w belong to
// one piece when join(u, w). `piece` starts with its seed, the piece's lowest
// vertex.
template <typename In, typename Join, typename Fn>
void ForEachConnectedPiece(const VertexGraph& graph, size_t n, In&& in, Join&& join, Fn&& fn) {
  std::vector<uint8_t> seen(n, 0);
  std::vector<uint32_t> stack, piece;
  for (uint32_t v = 0; v < n; ++v) {
    if (!in(v) || seen[v]) continue;
    piece.clear();
    seen[v] = 1;
    stack.assign(1, v);
    while (!stack.empty()) {
      const uint32_t u = stack.back();
      stack.pop_back();
      piece.push_back(u);
      if (u + 1 >= graph.offsets.size()) continue;
      for (uint32_t e = graph.offsets[u]; e < graph.offsets[u + 1]; ++e) {
        const uint32_t w = graph.targets[e];
        if (in(w) && !seen[w] && join(u, w)) {
          seen[w] = 1;
          stack.push_back(w);
        }
      }
    }
    fn(piece);
  }
}

// Connected pieces of the flagged vertices (flag[v] != 0) along mesh edges.
std::vector<std::vector<uint32_t>> FlaggedRegions(const VertexGraph& graph, const std::vector<uint8_t>& flag) {
  std::vector<std::vector<uint32_t>> regions;
  ForEachConnectedPiece(
      graph, flag.size(), [&](uint32_t v) { return flag[v] != 0; }, [](uint32_t, uint32_t) { return true; },
      [&](const std::vector<uint32_t>& piece) { regions.push_back(piece); });
  return regions;
}


}  // namespace

// A live segment: its point set in seed-frame coordinates (§3.2: S_j^k), with
// per-point features for ICP pair rejection and lost-point history, and its
// pose in the current frame (S_j^t = T_j^t S_j^k).
struct Tracker::LiveSegment {
  uint32_t id = 0;
  FrameId seed_frame_id{0};
  SegmentKind kind = SegmentKind::kConvexVolume;
  std::vector<Eigen::Vector3d> points, normals;  // seed coordinates
  std::vector<float> diameter, eccentricity;      // at the frame the point joined
  std::vector<uint32_t> point_ids;
  std::vector<uint32_t> lost_bits;  // bit k: lost k frames ago
  uint32_t next_point_id = 0;
  // Evenly spaced subset for ICP, as contiguous arrays.
  std::vector<Eigen::Vector3d> icp_points, icp_normals;
  std::vector<float> icp_diameter, icp_eccentricity;
  std::unique_ptr<PointIndex> seed_index;  // on `points` (rebuilt when they change)
  Eigen::Vector3d seed_centroid = Eigen::Vector3d::Zero();
  Rigid3d frame_from_seed, last_motion;
  std::deque<std::pair<FrameId, Rigid3d>> history;  // the window's poses
  std::deque<size_t> members;                       // member counts over the window
  std::vector<uint32_t> nearest_vertex;             // per point, this frame (UINT32_MAX = lost)
  // Per point: 1 when the vertex it came from had this segment as its primary
  // segment in the static segmentation. Static segments overlap; primary ids
  // follow the cores (disjoint at birth, moved rigidly), so the boundary
  // between two overlapping segments does not flicker with ties.
  std::vector<uint8_t> core;
  double reliability = 1.0;
  int unreliable_frames = 0;
  int repeat_frames = 0;
  int frames_tracked = 0;
  int unmatched_refreshes = 0;
  double icp_rms = 0.0;
  bool icp_ok = true;
  bool born_this_frame = false;

  void AddPoint(const Eigen::Vector3d& p, const Eigen::Vector3d& n, float d, float e, bool is_core = true) {
    core.push_back(is_core ? 1 : 0);
    points.push_back(p);
    normals.push_back(n);
    diameter.push_back(d);
    eccentricity.push_back(e);
    point_ids.push_back(next_point_id++);
    lost_bits.push_back(0);
    nearest_vertex.push_back(UINT32_MAX);
  }
  void Rebuild(size_t icp_count) {
    seed_index = std::make_unique<PointIndex>(points);
    std::vector<uint32_t> all(points.size());
    std::iota(all.begin(), all.end(), 0u);
    const std::vector<uint32_t> sub = Subsample(all, icp_count);
    icp_points.clear();
    icp_normals.clear();
    icp_diameter.clear();
    icp_eccentricity.clear();
    for (const uint32_t i : sub) {
      icp_points.push_back(points[i]);
      icp_normals.push_back(normals[i]);
      icp_diameter.push_back(diameter[i]);
      icp_eccentricity.push_back(eccentricity[i]);
    }
    seed_centroid = Eigen::Vector3d::Zero();
    for (const auto& p : points) seed_centroid += p;
    if (!points.empty()) seed_centroid /= static_cast<double>(points.size());
  }
  template <typename Keep>
  size_t Filter(const Keep& keep) {
    size_t out = 0;
    for (size_t i = 0; i < points.size(); ++i) {
      if (!keep(i)) continue;
      points[out] = points[i];
      normals[out] = normals[i];
      diameter[out] = diameter[i];
      eccentricity[out] = eccentricity[i];
      point_ids[out] = point_ids[i];
      lost_bits[out] = lost_bits[i];
      nearest_vertex[out] = nearest_vertex[i];
      core[out] = core[i];
      ++out;
    }
    const size_t removed = points.size() - out;
    points.resize(out);
    normals.resize(out);
    diameter.resize(out);
    eccentricity.resize(out);
    point_ids.resize(out);
    lost_bits.resize(out);
    nearest_vertex.resize(out);
    core.resize(out);
    return removed;
  }
};

// The ε-cover of one frame by the live segments.
struct Tracker::Cover {
  std::vector<int32_t> primary;   // per vertex: index into segments_, -1 = farther than ε from all
  std::vector<int32_t> nearest;   // per vertex: segment of the nearest point at any distance (-1: none)
  std::vector<float> distance;    // per vertex: to the nearest segment point
  // Memberships (primary included): vertex, segment index, distance; grouped by segment.
  std::vector<uint32_t> m_vertex, m_segment;
  std::vector<float> m_distance;
  std::vector<size_t> members;  // per segment index
};

Tracker::Tracker(const TrackerOptions& options) : options_(options) {}
Tracker::~Tracker() = default;
Tracker::Tracker(Tracker&&) noexcept = default;
Tracker& Tracker::operator=(Tracker&&) noexcept = default;

Result<Tracker> Tracker::Create(const TrackerOptions& options) {
  HC_RETURN_IF_ERROR(options.Validate());
  return Tracker(options);
}

std::vector<std::pair<FrameId, Rigid3d>> Tracker::History(uint32_t id) const {
  for (const auto& s : segments_) {
    if (s->id == id) return {s->history.begin(), s->history.end()};
  }
  return {};
}

Eigen::Vector3d Tracker::SeedCentroid(uint32_t id) const {
  for (const auto& s : segments_) {
    if (s->id == id) return s->seed_centroid;
  }
  return Eigen::Vector3d::Zero();
}

void Tracker::AddSegment(const FrameGeometry& frame, const std::vector<uint32_t>& vertices, SegmentKind kind,
                         FrameId frame_id, const std::vector<int32_t>* static_primary, int32_t label) {
  auto seg = std::make_unique<LiveSegment>();
  seg->id = next_id_++;
  seg->seed_frame_id = frame_id;
  seg->kind = kind;
  seg->born_this_frame = true;
  for (const uint32_t v : Subsample(vertices, options_.max_points_per_segment)) {
    seg->AddPoint(frame.positions()[v], frame.normals()[v], frame.Diameter(v), frame.Eccentricity(v),
                  static_primary == nullptr || (*static_primary)[v] == label);
    seg->nearest_vertex.back() = v;
  }
  seg->history.emplace_back(frame_id, Rigid3d());
  seg->Rebuild(options_.icp_points_per_segment);
  segments_.push_back(std::move(seg));
}

void Tracker::ComputeCover(const FrameGeometry& frame, Cover* cover) const {
  const size_t n = frame.size();
  const auto& positions = frame.positions();
  cover->primary.assign(n, -1);
  cover->nearest.assign(n, -1);
  cover->distance.assign(n, std::numeric_limits<float>::infinity());
  cover->m_vertex.clear();
  cover->m_segment.clear();
  cover->m_distance.clear();
  cover->members.assign(segments_.size(), 0);
  // Primary: the segment of the nearest core point within ε; a vertex that
  // only non-core points cover takes the nearest of those.
  std::vector<Eigen::Vector3d> tracked, core_tracked;
  std::vector<uint32_t> owner, core_owner;
  for (size_t i = 0; i < segments_.size(); ++i) {
    const LiveSegment& seg = *segments_[i];
    for (size_t k = 0; k < seg.points.size(); ++k) {
      const Eigen::Vector3d p = seg.frame_from_seed * seg.points[k];
      if (seg.core[k]) {
        core_tracked.push_back(p);
        core_owner.push_back(static_cast<uint32_t>(i));
      } else {
        tracked.push_back(p);
        owner.push_back(static_cast<uint32_t>(i));
      }
    }
  }
  if (tracked.empty() && core_tracked.empty()) return;
  const double eps_sq = epsilon_ * epsilon_;
  {
    const PointIndex core_index(core_tracked), index(tracked);
    // The nearest segment matters only within the adoption distance (step 4);
    // bounded searches prune the rest of the trees.
    const double reach = std::max(1.0, options_.adopt_epsilons) * epsilon_;
    const double reach_sq = reach * reach;
    // Vertices are independent (read-only trees, one output slot each): in
    // parallel over blocks, the same result as serially.
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 512), [&](const tbb::blocked_range<size_t>& range) {
    for (size_t v = range.begin(); v < range.end(); ++v) {
      double d_sq = 0.0;
      // Most vertices lie within ε of a core point: a search bounded by ε
      // finds that point (the nearest within the reach too) while pruning
      // far more of the tree; only the others search out to the reach.
      uint32_t k = core_index.NearestWithin(positions[v], eps_sq, &d_sq);
      if (k != UINT32_MAX) {
        cover->nearest[v] = static_cast<int32_t>(core_owner[k]);
        cover->distance[v] = static_cast<float>(std::sqrt(d_sq));
        cover->primary[v] = static_cast<int32_t>(core_owner[k]);
        continue;
      }
      k = core_index.NearestWithin(positions[v], reach_sq, &d_sq);
      if (k != UINT32_MAX) {
        cover->nearest[v] = static_cast<int32_t>(core_owner[k]);
        cover->distance[v] = static_cast<float>(std::sqrt(d_sq));
        if (d_sq <= eps_sq) {
          cover->primary[v] = static_cast<int32_t>(core_owner[k]);
          continue;
        }
      }
      double o_sq = 0.0;
      k = index.NearestWithin(positions[v], std::min(d_sq, reach_sq), &o_sq);
      if (k == UINT32_MAX || o_sq >= d_sq) continue;
      cover->nearest[v] = static_cast<int32_t>(owner[k]);
      cover->distance[v] = static_cast<float>(std::sqrt(o_sq));
      if (o_sq <= eps_sq) cover->primary[v] = static_cast<int32_t>(owner[k]);
    }
    });
  }
  // Every other segment within ε, found by growing each segment's primary
  // region over mesh edges while the vertices stay within ε of it (a
  // membership away from the segment's own region would need a search of
  // every segment from every vertex). Distances are taken in seed
  // coordinates against the segment's own kd-tree.
  std::vector<std::vector<uint32_t>> seeds(segments_.size());
  for (uint32_t v = 0; v < n; ++v) {
    if (cover->primary[v] >= 0) seeds[static_cast<size_t>(cover->primary[v])].push_back(v);
  }
  // Segments are independent: each grows its region in parallel into its own
  // lists (per-thread visit stamps), concatenated in segment order after, so
  // the result is the serial one.
  const VertexGraph& graph = frame.graph();
  const size_t n_seg = segments_.size();
  std::vector<std::vector<uint32_t>> grown(n_seg);
  std::vector<std::vector<float>> grown_distance(n_seg);
  tbb::enumerable_thread_specific<std::vector<uint32_t>> stamps([n] { return std::vector<uint32_t>(n, 0); });
  tbb::parallel_for(size_t{0}, n_seg, [&](size_t i) {
    std::vector<uint32_t>& stamp = stamps.local();
    const LiveSegment& seg = *segments_[i];
    const uint32_t gen = static_cast<uint32_t>(i + 1);
    const Rigid3d seed_from_frame = seg.frame_from_seed.Inverse();
    std::vector<uint32_t>& queue = grown[i];
    std::vector<float>& dist = grown_distance[i];
    for (const uint32_t v : seeds[i]) {
      stamp[v] = gen;
      queue.push_back(v);
      dist.push_back(cover->distance[v]);
    }
    for (size_t q = 0; q < queue.size(); ++q) {
      const uint32_t u = queue[q];
      for (uint32_t e = graph.offsets[u]; e < graph.offsets[u + 1]; ++e) {
        const uint32_t w = graph.targets[e];
        if (stamp[w] == gen) continue;
        stamp[w] = gen;
        if (cover->primary[w] < 0) continue;  // farther than ε from every segment
        double d_sq = 0.0;
        if (seg.seed_index->NearestWithin(seed_from_frame * positions[w], eps_sq, &d_sq) == UINT32_MAX) continue;
        queue.push_back(w);
        dist.push_back(static_cast<float>(std::sqrt(d_sq)));
      }
    }
  });
  for (size_t i = 0; i < n_seg; ++i) {
    cover->m_vertex.insert(cover->m_vertex.end(), grown[i].begin(), grown[i].end());
    cover->m_segment.insert(cover->m_segment.end(), grown[i].size(), static_cast<uint32_t>(i));
    cover->m_distance.insert(cover->m_distance.end(), grown_distance[i].begin(), grown_distance[i].end());
    cover->members[i] = grown[i].size();
  }
}

void Tracker::RetireAtRefresh(const std::vector<uint8_t>& retire, TrackerSummary* s) {
  std::vector<std::unique_ptr<LiveSegment>> kept;
  for (size_t j = 0; j < segments_.size(); ++j) {
    if (retire[j]) {
      ++s->retired_segments;
      ++s->drift_retired;
    } else {
      kept.push_back(std::move(segments_[j]));
    }
  }
  segments_ = std::move(kept);
}

void Tracker::Refresh(const FrameGeometry& frame, const SegmentationResult& segmentation, FrameId frame_id,
                      Cover* cover, TrackerSummary* s) {
  // Each static segment is matched to the live segment whose primary region
  // it shares most (score: shared / union), one to one, best scores first.
  const auto& cands = segmentation.segments;
  const size_t n_live = segments_.size();
  if (options_.refresh_overlay) {
    RefreshOverlay(frame, segmentation, frame_id, *cover, s);
    return;
  }
  // Static segments overlap; they are compared by their primary regions (a
  // partition of the frame, like the live segments' primary regions), so the
  // band a segment shares with its neighbours does not decide its match.
  std::vector<std::vector<uint32_t>> region(cands.size());
  for (uint32_t v = 0; v < segmentation.primary.size(); ++v) {
    const int32_t c = segmentation.primary[v];
    if (c >= 0 && static_cast<size_t>(c) < cands.size()) region[static_cast<size_t>(c)].push_back(v);
  }
  auto members = [&](uint32_t c) -> const std::vector<uint32_t>& { return region[c]; };
  std::vector<size_t> primary_size(n_live, 0);
  for (const int32_t p : cover->primary) {
    if (p >= 0) ++primary_size[static_cast<size_t>(p)];
  }
  struct Pair {
    double score;
    uint32_t cand, live;
  };
  std::vector<Pair> pairs;
  std::vector<size_t> shared(n_live), most_shared(n_live, 0);
  for (uint32_t c = 0; c < cands.size(); ++c) {
    std::fill(shared.begin(), shared.end(), 0);
    for (const uint32_t v : members(c)) {
      const int32_t p = cover->primary[v];
      if (p >= 0) ++shared[static_cast<size_t>(p)];
    }
    for (uint32_t j = 0; j < n_live; ++j) {
      if (shared[j] == 0) continue;
      most_shared[j] = std::max(most_shared[j], shared[j]);
      const double uni = static_cast<double>(members(c).size() + primary_size[j] - shared[j]);
      pairs.push_back({static_cast<double>(shared[j]) / uni, c, j});
    }
  }
  std::sort(pairs.begin(), pairs.end(), [](const Pair& a, const Pair& b) {
    if (a.score != b.score) return a.score > b.score;
    return std::make_pair(a.cand, a.live) < std::make_pair(b.cand, b.live);
  });
  std::vector<int32_t> match_of_live(n_live, -1), match_of_cand(cands.size(), -1);
  for (const Pair& p : pairs) {
    if (p.score < options_.refresh_match_overlap) break;
    if (match_of_live[p.live] >= 0 || match_of_cand[p.cand] >= 0) continue;
    match_of_live[p.live] = static_cast<int32_t>(p.cand);
    match_of_cand[p.cand] = static_cast<int32_t>(p.live);
  }
  if (options_.refresh_mutual_overlap < options_.refresh_match_overlap) {
    // Second round among the leftovers: a live segment and a static segment
    // that are each other's best remaining match (the static segmentation
    // cut the part a little differently this time) keep the id.
    std::vector<double> best_live(n_live, 0.0), best_cand(cands.size(), 0.0);
    for (const Pair& p : pairs) {
      if (match_of_live[p.live] >= 0 || match_of_cand[p.cand] >= 0) continue;
      best_live[p.live] = std::max(best_live[p.live], p.score);
      best_cand[p.cand] = std::max(best_cand[p.cand], p.score);
    }
    for (const Pair& p : pairs) {
      if (p.score < options_.refresh_mutual_overlap) break;
      if (match_of_live[p.live] >= 0 || match_of_cand[p.cand] >= 0) continue;
      if (p.score < best_live[p.live] || p.score < best_cand[p.cand]) continue;
      match_of_live[p.live] = static_cast<int32_t>(p.cand);
      match_of_cand[p.cand] = static_cast<int32_t>(p.live);
    }
  }
  // Matched: the segment's point set becomes the static segment's vertices,
  // in its seed coordinates (the thesis refines a segment by its tracking,
  // §3.3.2; here the frame's own segmentation refines it too, so a segment
  // that slid along a limb is pulled back to the part it stands for).
  for (size_t j = 0; j < n_live; ++j) {
    LiveSegment& seg = *segments_[j];
    if (match_of_live[j] < 0) {
      ++seg.unmatched_refreshes;
      continue;
    }
    seg.unmatched_refreshes = 0;
    const Segment& c = cands[static_cast<size_t>(match_of_live[j])];
    std::vector<uint32_t> vs;
    for (const VertexId v : c.vertices) vs.push_back(v.value);
    const Rigid3d seed_from_frame = seg.frame_from_seed.Inverse();
    seg.seed_index.reset();
    seg.Filter([](size_t) { return false; });
    for (const uint32_t v : Subsample(vs, options_.max_points_per_segment)) {
      seg.AddPoint(seed_from_frame * frame.positions()[v], seed_from_frame.rotation * frame.normals()[v],
                   frame.Diameter(v), frame.Eccentricity(v), segmentation.primary[v] == match_of_live[j]);
      seg.nearest_vertex.back() = v;
    }
    seg.kind = c.kind;
    seg.Rebuild(options_.icp_points_per_segment);
    ++s->refreshed_segments;
  }
  // Live segments that no static segment matched twice in a row stand for
  // nothing the frames show any more (a segment that drifted across parts):
  // retired, and static segments left unmatched that no single live segment
  // mostly covers take their place (§3.4.1's repetition rule).
  std::vector<uint8_t> retire(n_live, 0);
  for (size_t j = 0; j < n_live; ++j) {
    // A segment that lies inside one static segment stands for a part the
    // frame merged with others (an arm laid on the belly, §3.5): it is
    // kept, tracked by ICP through the contact, not retired.
    const bool contained = options_.refresh_keep_contained > 0.0 && primary_size[j] > 0 &&
                           static_cast<double>(most_shared[j]) >=
                               options_.refresh_keep_contained * static_cast<double>(primary_size[j]);
    retire[j] = !contained && segments_[j]->unmatched_refreshes >= options_.refresh_retire_after ? 1 : 0;
  }
  RetireAtRefresh(retire, s);
  // An unmatched static segment is added unless a live segment kept without
  // a match (one contained in a merged static segment) already holds most of
  // its region in this frame's cover (§3.4.1's repetition rule). Matched
  // segments now hold their own static regions, disjoint from this one; a
  // retired segment's region is uncovered. (Proximity within ε is no test
  // here: ε is wider than a hand or a neck, so the neighbours of a small
  // part would always "cover" it.)
  std::vector<size_t> count(n_live);
  for (uint32_t c = 0; c < cands.size(); ++c) {
    if (match_of_cand[c] >= 0 || members(c).size() < options_.region_min_vertices) continue;
    std::fill(count.begin(), count.end(), 0);
    for (const uint32_t v : members(c)) {
      const int32_t p = cover->primary[v];
      if (p >= 0 && !retire[static_cast<size_t>(p)] && match_of_live[static_cast<size_t>(p)] < 0) {
        ++count[static_cast<size_t>(p)];
      }
    }
    const size_t most = count.empty() ? 0 : *std::max_element(count.begin(), count.end());
    if (static_cast<double>(most) >= options_.candidate_repeat_overlap * static_cast<double>(members(c).size())) {
      continue;
    }
    std::vector<uint32_t> vs;
    for (const VertexId v : cands[c].vertices) vs.push_back(v.value);
    AddSegment(frame, vs, cands[c].kind, frame_id, &segmentation.primary, static_cast<int32_t>(c));
    ++s->new_segments;
  }
}

void Tracker::RefreshOverlay(const FrameGeometry& frame, const SegmentationResult& segmentation, FrameId frame_id,
                             const Cover& cover, TrackerSummary* s) {
  // Overlay of the two partitions of this frame: the live segments' primary
  // regions and the static segments' primary regions. A cell is the set of
  // vertices with live primary j and static primary c.
  const size_t n = frame.size();
  const size_t n_live = segments_.size();
  const size_t n_cand = segmentation.segments.size();
  std::vector<size_t> live_size(n_live, 0);
  std::unordered_map<uint64_t, size_t> cell_size;
  for (uint32_t v = 0; v < n; ++v) {
    const int32_t j = cover.primary[v], c = segmentation.primary[v];
    if (j < 0) continue;
    ++live_size[static_cast<size_t>(j)];
    if (c >= 0) ++cell_size[(uint64_t{static_cast<uint32_t>(j)} << 32) | static_cast<uint32_t>(c)];
  }
  std::vector<int32_t> keep_cell(n_live, -1);  // static segment whose cell the live one keeps
  std::vector<size_t> best(n_live, 0);          // that cell's size
  std::vector<size_t> region_size(n_cand, 0);
  for (const int32_t c : segmentation.primary) {
    if (c >= 0) ++region_size[static_cast<size_t>(c)];
  }
  std::vector<uint8_t> retire(n_live, 0);
  {
    // Identity by one-to-one matching on shared / union of the primary
    // regions (best first): a live segment keeps its id only where this
    // frame's cut shows the same part; the cell is what it keeps.
    struct Pair {
      double score;
      uint32_t live, cand;
    };
    std::vector<Pair> pairs;
    for (const auto& [key, size] : cell_size) {
      const uint32_t j = static_cast<uint32_t>(key >> 32), c = static_cast<uint32_t>(key & 0xFFFFFFFFu);
      pairs.push_back({static_cast<double>(size) / static_cast<double>(live_size[j] + region_size[c] - size), j, c});
    }
    std::sort(pairs.begin(), pairs.end(), [](const Pair& a, const Pair& b) {
      if (a.score != b.score) return a.score > b.score;
      return std::make_pair(a.live, a.cand) < std::make_pair(b.live, b.cand);
    });
    std::vector<uint8_t> cand_used(n_cand, 0);
    for (const Pair& p : pairs) {
      if (p.score < options_.refresh_match_overlap) break;
      if (keep_cell[p.live] >= 0 || cand_used[p.cand]) continue;
      keep_cell[p.live] = static_cast<int32_t>(p.cand);
      best[p.live] = cell_size[(uint64_t{p.live} << 32) | p.cand];
      cand_used[p.cand] = 1;
    }
  }
  // A matched live segment keeps its cell when that holds most of its
  // region: the segment shrinks to what this frame's cut confirms, never
  // grows across a static boundary. One unmatched, or whose cell holds less
  // than `refresh_overlay_keep` of it (it straddles, or slid onto another
  // part), stands for no part the frame shows: retired.
  for (size_t j = 0; j < n_live; ++j) {
    if (keep_cell[j] < 0 || best[j] < options_.region_min_vertices ||
        static_cast<double>(best[j]) < options_.refresh_overlay_keep * static_cast<double>(live_size[j])) {
      retire[j] = 1;
      keep_cell[j] = -1;
    }
  }
  std::vector<uint8_t> kept(n, 0);
  std::vector<std::vector<uint32_t>> cell_vertices(n_live);
  for (uint32_t v = 0; v < n; ++v) {
    const int32_t j = cover.primary[v];
    if (j >= 0 && keep_cell[static_cast<size_t>(j)] >= 0 && keep_cell[static_cast<size_t>(j)] == segmentation.primary[v]) {
      kept[v] = 1;
      cell_vertices[static_cast<size_t>(j)].push_back(v);
    }
  }
  for (size_t j = 0; j < n_live; ++j) {
    if (retire[j]) continue;
    LiveSegment& seg = *segments_[j];
    const Rigid3d seed_from_frame = seg.frame_from_seed.Inverse();
    seg.seed_index.reset();
    seg.Filter([](size_t) { return false; });
    for (const uint32_t v : Subsample(cell_vertices[j], options_.max_points_per_segment)) {
      seg.AddPoint(seed_from_frame * frame.positions()[v], seed_from_frame.rotation * frame.normals()[v],
                   frame.Diameter(v), frame.Eccentricity(v), true);
      seg.nearest_vertex.back() = v;
    }
    seg.Rebuild(options_.icp_points_per_segment);
    ++s->refreshed_segments;
  }
  // What no kept cell holds, per static segment: its connected pieces of at
  // least region_min_vertices and `refresh_overlay_new` of the static
  // region become new segments (the part the frame shows and no live segment
  // stands for); smaller ones are left to the cover (adoption).
  std::vector<uint8_t> left(n, 0);
  for (uint32_t v = 0; v < n; ++v) left[v] = !kept[v] && segmentation.primary[v] >= 0 ? 1 : 0;
  RetireAtRefresh(retire, s);
  ForEachConnectedPiece(
      frame.graph(), n, [&](uint32_t v) { return left[v] != 0; },
      [&](uint32_t u, uint32_t w) { return segmentation.primary[w] == segmentation.primary[u]; },
      [&](std::vector<uint32_t>& piece) {
        const int32_t c = segmentation.primary[piece.front()];
        if (piece.size() < options_.region_min_vertices ||
            static_cast<double>(piece.size()) <
                options_.refresh_overlay_new * static_cast<double>(region_size[static_cast<size_t>(c)])) {
          return;
        }
        std::sort(piece.begin(), piece.end());
        AddSegment(frame, piece, segmentation.segments[static_cast<size_t>(c)].kind, frame_id, nullptr, 0);
        ++s->new_segments;
      });
}

TrackerFrame Tracker::Track(const TriangleMesh& input, FrameId frame_id) {
  Stopwatch total;
  TrackerFrame out;
  TrackerSummary& s = out.summary;
  s.frame_id = frame_id;
  s.vertices = input.num_vertices();
  s.faces = input.num_faces();
  out.primary.assign(input.num_vertices(), kNoTrackedSegment);
  Cover cover;

  auto report = [&](const FrameGeometry* frame) {
    for (size_t i = 0; i < segments_.size(); ++i) {
      const LiveSegment& seg = *segments_[i];
      TrackedSegment t;
      t.id = seg.id;
      t.reliability = seg.reliability;
      t.frame_from_seed = seg.frame_from_seed;
      t.seed_frame_id = seg.seed_frame_id;
      t.kind = seg.kind;
      t.born_this_frame = seg.born_this_frame;
      t.icp_rms = seg.icp_rms;
      t.icp_ok = seg.icp_ok;
      t.points = seg.points.size();
      t.member_count = i < cover.members.size() ? cover.members[i] : 0;
      t.window_size = std::accumulate(seg.members.begin(), seg.members.end(), size_t{0});
      if (options_.report_points && frame != nullptr) {
        for (size_t k = 0; k < seg.points.size(); ++k) {
          t.point_positions.push_back(seg.frame_from_seed * seg.points[k]);
          t.point_ids.push_back(seg.point_ids[k]);
          t.point_vertices.push_back(seg.nearest_vertex[k]);
        }
      }
      out.segments.push_back(std::move(t));
    }
    std::sort(out.segments.begin(), out.segments.end(), [](auto& a, auto& b) { return a.id < b.id; });
    for (const int32_t p : out.primary) {
      if (p == kNoTrackedSegment) continue;
      auto it = std::lower_bound(out.segments.begin(), out.segments.end(), static_cast<uint32_t>(p),
                                 [](const TrackedSegment& a, uint32_t id) { return a.id < id; });
      if (it != out.segments.end() && it->id == static_cast<uint32_t>(p)) ++it->vertex_count;
    }
    s.live_segments = segments_.size();
    s.epsilon = epsilon_;
    s.uncovered_vertices =
        static_cast<size_t>(std::count(out.primary.begin(), out.primary.end(), kNoTrackedSegment));
    s.ms_total = Ms(total);
  };

  // Degenerate input: skip the frame, keep the segments (their poses stay).
  bool finite = true;
  for (const auto& p : input.positions) finite = finite && p.allFinite();
  std::string degenerate;
  if (input.num_vertices() < options_.min_vertices || input.num_faces() < options_.min_faces) {
    degenerate = "mesh too small (" + std::to_string(input.num_vertices()) + " vertices, " +
                 std::to_string(input.num_faces()) + " faces; need " + std::to_string(options_.min_vertices) + "/" +
                 std::to_string(options_.min_faces) + ")";
  } else if (!finite) {
    degenerate = "mesh has non-finite vertex positions";
  } else if (!input.IsConsistent()) {
    degenerate = "mesh has out-of-range face indices or attribute arrays of the wrong size";
  }
  if (!degenerate.empty()) {
    s.degenerate = true;
    s.warnings.push_back(degenerate + ": frame skipped, segments kept");
    for (auto& seg : segments_) seg->born_this_frame = false;
    report(nullptr);
    return out;
  }
  // The topology check (for the warning) and the frame's geometry are
  // independent reads of the input: side by side.
  Stopwatch feature_watch;
  TopologyReport topo;
  std::unique_ptr<FrameGeometry> built;
  tbb::parallel_invoke([&] { topo = AnalyzeTopology(input); },
                       [&] { built = FrameGeometry::Build(input, options_.features); });
  const std::unique_ptr<FrameGeometry> frame = std::move(built);
  if (!topo.manifold || !topo.closed) {
    s.warnings.push_back("mesh is not a closed manifold (" + topo.ToString() + "): tracking it anyway");
  }
  const auto& positions = frame->positions();
  const auto& normals = frame->normals();
  s.ms_features = Ms(feature_watch);

  // 1. Every live segment to this frame by ICP from its predicted pose
  //    (§3.3.1), then its lost points, reliability and pruning (§3.3.2).
  Stopwatch icp_watch;
  const uint32_t window_mask =
      options_.window_frames >= 32 ? 0xFFFFFFFFu : ((1u << options_.window_frames) - 1u);
  const int prune_count = std::max(
      1, static_cast<int>(std::ceil(options_.prune_lost_share * static_cast<double>(options_.window_frames))));
  if (epsilon_ > 0.0) {
    IcpOptions icp = options_.icp;
    if (icp.max_pair_distance == 0.0) icp.max_pair_distance = options_.max_pair_epsilons * epsilon_;
    const double eps_sq = epsilon_ * epsilon_;
    // Segments are registered independently (each reads the frame and writes
    // only its own state; the frame's diameter cache is safe to share), so
    // in parallel, with per-segment counts summed after: the serial result.
    frame->PrepareDiameters();
    struct Counts {
      size_t feature_rejected = 0, failures = 0, pruned = 0;
    };
    std::vector<Counts> counts(segments_.size());
    tbb::parallel_for(size_t{0}, segments_.size(), [&](size_t seg_index) {
      LiveSegment& seg = *segments_[seg_index];
      Counts& c = counts[seg_index];
      seg.born_this_frame = false;
      IcpFeatures features{&seg.icp_diameter, &seg.icp_eccentricity, frame.get()};
      // Constant-velocity prediction: the last frame-to-frame motion again;
      // then the last pose (the prediction may overshoot a stop); then
      // without feature rejection (a merged component renormalises the
      // eccentricity, e.g. two actors shaking hands).
      const Rigid3d predicted = Orthonormalized(seg.last_motion * seg.frame_from_seed);
      auto aligned = AlignSegment(seg.icp_points, seg.icp_normals, positions, normals, frame->index(), predicted,
                                  icp, &features);
      if (!aligned.ok()) {
        aligned = AlignSegment(seg.icp_points, seg.icp_normals, positions, normals, frame->index(),
                               seg.frame_from_seed, icp, &features);
      }
      if (!aligned.ok()) {
        aligned = AlignSegment(seg.icp_points, seg.icp_normals, positions, normals, frame->index(), predicted, icp);
      }
      if (aligned.ok()) {
        seg.last_motion = Orthonormalized(aligned->target_from_source * seg.frame_from_seed.Inverse());
        seg.frame_from_seed = aligned->target_from_source;
        seg.icp_rms = aligned->rms;
        seg.icp_ok = true;
        c.feature_rejected = aligned->feature_rejected;
      } else {
        seg.icp_ok = false;
        seg.last_motion = Rigid3d();
        c.failures = 1;
      }
      // Lost points (eq. 3.2): farther than ε from every vertex of this frame.
      size_t n_lost = 0;
      for (size_t k = 0; k < seg.points.size(); ++k) {
        double d_sq = 0.0;
        const uint32_t v = frame->index().NearestWithin(seg.frame_from_seed * seg.points[k], eps_sq, &d_sq);
        const bool lost = v == UINT32_MAX;
        seg.nearest_vertex[k] = lost ? UINT32_MAX : v;
        seg.lost_bits[k] = (seg.lost_bits[k] << 1) | (lost ? 1u : 0u);
        n_lost += lost ? 1 : 0;
      }
      seg.reliability = seg.points.empty() ? 0.0
                                           : 1.0 - static_cast<double>(n_lost) / static_cast<double>(seg.points.size());
      ++seg.frames_tracked;
      // Prune points lost in most frames of a full window ("points that are
      // lost several times ... are unlikely to be part of the actual
      // segment", §3.3.2), unless too few would remain for ICP: a segment
      // that loses that much is left to the reliability rule (discarded).
      if (seg.frames_tracked >= options_.window_frames) {
        size_t prunable = 0;
        for (const uint32_t bits : seg.lost_bits) {
          prunable += std::popcount(bits & window_mask) >= prune_count ? 1 : 0;
        }
        if (prunable > 0 && seg.points.size() - prunable >= 2 * options_.icp.min_pairs) {
          seg.seed_index.reset();
          c.pruned = seg.Filter(
              [&](size_t k) { return std::popcount(seg.lost_bits[k] & window_mask) < prune_count; });
          seg.Rebuild(options_.icp_points_per_segment);
        }
      }
      // A frame sent again (a publisher repeating frame 0 until a subscriber
      // joins) replaces its pose: the history has one entry per frame.
      if (!seg.history.empty() && seg.history.back().first == frame_id) {
        seg.history.back().second = seg.frame_from_seed;
      } else {
        seg.history.emplace_back(frame_id, seg.frame_from_seed);
      }
      while (seg.history.size() > static_cast<size_t>(options_.window_frames)) seg.history.pop_front();
    });
    for (const Counts& c : counts) {
      s.feature_rejected_pairs += c.feature_rejected;
      s.icp_failures += c.failures;
      s.pruned_points += c.pruned;
    }
  }
  s.ms_icp = Ms(icp_watch);

  // 2. Retire segments unreliable for too long (the part left or the
  //    registration failed for good: "we discard such segments altogether",
  //    §3.3.2) and repetitions of a smaller segment over the whole window
  //    (flagged by the greedy pass at the end of the previous frames, §3.4.1).
  for (auto it = segments_.begin(); it != segments_.end();) {
    LiveSegment& seg = **it;
    if (seg.frames_tracked > 0 && seg.reliability < options_.retire_reliability) {
      ++seg.unreliable_frames;
    } else {
      seg.unreliable_frames = 0;
    }
    const bool unreliable = seg.unreliable_frames >= options_.retire_after_frames;
    const bool repetition = seg.repeat_frames >= options_.window_frames;
    if (unreliable || repetition) {
      ++s.retired_segments;
      if (repetition && !unreliable) ++s.repetitions_retired;
      it = segments_.erase(it);
      continue;
    }
    ++it;
  }

  // The static segmentation of this frame (§2), run at most once, when the
  // refresh or an uncovered region needs it. Visibility needs the closed
  // surface (a region cut out of it has holes every ray escapes through), so
  // the whole frame is segmented and its segments are taken where needed.
  std::optional<SegmentationResult> segmentation;
  bool segmentation_tried = false;
  auto segment_frame = [&]() -> const SegmentationResult* {
    if (!segmentation_tried) {
      segmentation_tried = true;
      Stopwatch seg_watch;
      s.resegmented = true;
      frames_since_segmentation_ = 0;
      SegmentationOptions seg_options = options_.segmentation;
      if (epsilon_ > 0.0 && seg_options.epsilon == 0.0) seg_options.epsilon = epsilon_;
      auto r = SegmentConvex(input, seg_options);
      if (!r.ok()) {
        s.warnings.push_back("segmentation failed: " + r.status().ToString());
      } else {
        for (const auto& w : r->summary.warnings) s.warnings.push_back("segmentation: " + w);
        if (epsilon_ == 0.0) epsilon_ = options_.epsilon > 0.0 ? options_.epsilon : r->summary.epsilon;
        segmentation = std::move(*r);
      }
      s.ms_segment += Ms(seg_watch);
    }
    return segmentation ? &*segmentation : nullptr;
  };

  // 3. The ε-cover of this frame by the live segments.
  Stopwatch cover_watch;
  ComputeCover(*frame, &cover);
  s.ms_cover = Ms(cover_watch);
  ++frames_since_segmentation_;
  bool refresh_due = options_.refresh_frames > 0 && frames_since_segmentation_ >= options_.refresh_frames;
  if (options_.refresh_on_uncovered && options_.refresh_frames > 0 && !refresh_due && !segments_.empty()) {
    // A large uncovered region segments this frame anyway (step 4): the
    // refresh comes at no extra segmentation then, and the frame that shows
    // something new (parts separating again after a contact) is the one
    // whose cut the live segments should be checked against.
    std::vector<uint8_t> flag(positions.size(), 0);
    size_t flagged = 0;
    for (size_t v = 0; v < positions.size(); ++v) flagged += flag[v] = cover.primary[v] < 0 ? 1 : 0;
    if (flagged < options_.region_min_vertices) flag.clear();
    for (const auto& r : FlaggedRegions(frame->graph(), flag)) {
      if (r.size() >= options_.region_min_vertices) {
        refresh_due = true;
        break;
      }
    }
  }
  if (refresh_due && !segments_.empty()) {
    if (const SegmentationResult* r = segment_frame()) {
      Refresh(*frame, *r, frame_id, &cover, &s);
      Stopwatch again;
      ComputeCover(*frame, &cover);
      s.ms_cover += Ms(again);
    }
  }
  std::vector<uint8_t> uncovered(positions.size(), 0);
  for (size_t v = 0; v < positions.size(); ++v) uncovered[v] = cover.primary[v] < 0 ? 1 : 0;
  s.uncovered_before = static_cast<size_t>(std::count(uncovered.begin(), uncovered.end(), uint8_t{1}));

  // 4. Uncovered vertices: new segments where a large region is uncovered,
  //    adoption or a patch for the rest, so that equation 3.1 holds.
  if (s.uncovered_before > 0) {
    bool changed = false;
    const auto regions = FlaggedRegions(frame->graph(), uncovered);
    std::vector<uint8_t> big(positions.size(), 0);
    bool any_big = segments_.empty();
    for (const auto& r : regions) {
      if (r.size() >= options_.region_min_vertices) {
        any_big = true;
        for (const uint32_t v : r) big[v] = 1;
      }
    }
    if (segments_.empty()) {
      for (size_t v = 0; v < positions.size(); ++v) big[v] = uncovered[v];
    }
    const SegmentationResult* segmented = any_big ? segment_frame() : nullptr;
    if (segmented) {
      {
        // Candidates: static segments with a vertex in a large uncovered
        // region, smallest first (§3.3.2: the cover is built from the
        // smallest segments up, so repetitions keep the tightest one).
        const auto& cands = segmented->segments;
        std::vector<uint32_t> order;
        for (uint32_t c = 0; c < cands.size(); ++c) {
          for (const VertexId v : cands[c].vertices) {
            if (big[v.value]) {
              order.push_back(c);
              break;
            }
          }
        }
        std::stable_sort(order.begin(), order.end(),
                         [&](uint32_t a, uint32_t b) { return cands[a].vertices.size() < cands[b].vertices.size(); });
        // Memberships of each vertex: live segments (from the cover) and accepted candidates.
        const size_t live = segments_.size();
        std::vector<std::vector<uint32_t>> member_of(positions.size());
        for (size_t m = 0; m < cover.m_vertex.size(); ++m) member_of[cover.m_vertex[m]].push_back(cover.m_segment[m]);
        std::vector<uint8_t> still = big;
        std::vector<uint32_t> skipped;
        auto accept = [&](uint32_t c) {
          std::vector<uint32_t> vs;
          for (const VertexId v : cands[c].vertices) {
            vs.push_back(v.value);
            still[v.value] = 0;
            member_of[v.value].push_back(static_cast<uint32_t>(live + c));
          }
          AddSegment(*frame, vs, cands[c].kind, frame_id, &segmented->primary, static_cast<int32_t>(c));
          ++s.new_segments;
          changed = true;
        };
        for (const uint32_t c : order) {
          const auto& vs = cands[c].vertices;
          size_t fresh = 0;
          std::vector<std::pair<uint32_t, size_t>> counts;  // (segment, shared vertices)
          for (const VertexId v : vs) {
            fresh += still[v.value];
            for (const uint32_t a : member_of[v.value]) {
              auto it = std::find_if(counts.begin(), counts.end(), [a](auto& p) { return p.first == a; });
              if (it == counts.end()) {
                counts.emplace_back(a, 1);
              } else {
                ++it->second;
              }
            }
          }
          if (fresh == 0) continue;  // its region is covered already
          size_t most = 0;
          for (const auto& [a, k] : counts) most = std::max(most, k);
          if (static_cast<double>(most) >= options_.candidate_repeat_overlap * static_cast<double>(vs.size())) {
            skipped.push_back(c);  // a repetition of an accepted segment (§3.4.1)
            continue;
          }
          accept(c);
        }
        // The cover must be complete (§3.4.2): repetitions that still hold a
        // large uncovered piece are taken after all, smallest first.
        for (const uint32_t c : skipped) {
          size_t fresh = 0;
          for (const VertexId v : cands[c].vertices) fresh += still[v.value];
          if (fresh >= options_.region_min_vertices) accept(c);
        }
      }
    }
    if (epsilon_ == 0.0) {
      // The first segmentation failed: an ε from the mesh itself (§2.5.1 rule on the input mesh).
      epsilon_ = options_.epsilon > 0.0 ? options_.epsilon : 3.0 * input.AverageEdgeLength();
    }
    // What is still uncovered: recompute against the new segments' vertices
    // (they cover their own vertices exactly), then adopt or patch.
    if (changed) {
      ComputeCover(*frame, &cover);
      for (size_t v = 0; v < positions.size(); ++v) uncovered[v] = cover.primary[v] < 0 ? 1 : 0;
    }
    const double adopt = options_.adopt_epsilons * epsilon_;
    std::vector<uint8_t> orphan(positions.size(), 0);
    std::vector<std::vector<uint32_t>> adopted(segments_.size());
    for (uint32_t v = 0; v < positions.size(); ++v) {
      if (!uncovered[v]) continue;
      if (cover.nearest[v] >= 0 && cover.distance[v] <= adopt) {
        adopted[static_cast<size_t>(cover.nearest[v])].push_back(v);
      } else {
        orphan[v] = 1;
      }
    }
    for (size_t i = 0; i < segments_.size(); ++i) {
      if (adopted[i].empty()) continue;
      // The segment grows by the vertices it nearly covers, in seed coordinates.
      LiveSegment& seg = *segments_[i];
      const Rigid3d seed_from_frame = seg.frame_from_seed.Inverse();
      seg.seed_index.reset();
      for (const uint32_t v : adopted[i]) {
        seg.AddPoint(seed_from_frame * positions[v], seed_from_frame.rotation * normals[v], frame->Diameter(v),
                     frame->Eccentricity(v));
        seg.nearest_vertex.back() = v;
      }
      seg.Rebuild(options_.icp_points_per_segment);
      s.adopted_vertices += adopted[i].size();
      changed = true;
    }
    // Far from everything and too small for segmentation (or missed by it):
    // a patch of its own, with the mesh around it within ε so ICP has points.
    std::vector<uint32_t> near;
    for (const auto& region : FlaggedRegions(frame->graph(), orphan)) {
      std::vector<uint8_t> in(positions.size(), 0);
      std::vector<uint32_t> vs;
      for (const uint32_t v : region) {
        frame->index().Radius(positions[v], epsilon_, near);
        for (const uint32_t w : near) {
          if (!in[w]) {
            in[w] = 1;
            vs.push_back(w);
          }
        }
        if (!in[v]) {
          in[v] = 1;
          vs.push_back(v);
        }
      }
      std::sort(vs.begin(), vs.end());
      AddSegment(*frame, vs, SegmentKind::kComponent, frame_id, nullptr, 0);
      ++s.new_segments;
      ++s.patch_segments;
      changed = true;
    }
    if (changed) {
      Stopwatch again;
      ComputeCover(*frame, &cover);
      s.ms_cover += Ms(again);
    }
  }

  // 5. The window: each segment's size (members summed over the window,
  //    §3.3.2) and the greedy repetition test of §3.4.1, smallest first: a
  //    segment with `repeat_overlap` of its members within ε of one accepted
  //    smaller segment is a repetition in this frame; one that stays so for
  //    the whole window is retired at the next frame.
  const size_t n_seg = segments_.size();
  for (size_t i = 0; i < n_seg; ++i) {
    LiveSegment& seg = *segments_[i];
    seg.members.push_back(cover.members[i]);
    while (seg.members.size() > static_cast<size_t>(options_.window_frames)) seg.members.pop_front();
  }
  {
    std::vector<std::vector<uint32_t>> member_of(positions.size());
    for (size_t m = 0; m < cover.m_vertex.size(); ++m) member_of[cover.m_vertex[m]].push_back(cover.m_segment[m]);
    std::vector<size_t> shared(n_seg * n_seg, 0);  // shared[j * n + a]: members of j also within ε of a
    for (const auto& ms : member_of) {
      for (const uint32_t j : ms) {
        for (const uint32_t a : ms) {
          if (a != j) ++shared[j * n_seg + a];
        }
      }
    }
    std::vector<size_t> order(n_seg);
    std::iota(order.begin(), order.end(), size_t{0});
    std::vector<size_t> size(n_seg);
    for (size_t i = 0; i < n_seg; ++i) {
      size[i] = std::accumulate(segments_[i]->members.begin(), segments_[i]->members.end(), size_t{0});
    }
    std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
      return size[a] != size[b] ? size[a] < size[b] : segments_[a]->id < segments_[b]->id;
    });
    std::vector<size_t> accepted;
    for (const size_t j : order) {
      const size_t m = cover.members[j];
      bool repetition = false;
      for (const size_t a : accepted) {
        if (m > 0 && static_cast<double>(shared[j * n_seg + a]) >= options_.repeat_overlap * static_cast<double>(m)) {
          repetition = true;
          break;
        }
      }
      LiveSegment& seg = *segments_[j];
      if (repetition) {
        ++seg.repeat_frames;
      } else {
        seg.repeat_frames = 0;
        accepted.push_back(j);
      }
    }
  }

  // 6. Output: primary ids and the other memberships.
  for (size_t v = 0; v < positions.size(); ++v) {
    if (cover.primary[v] >= 0) out.primary[v] = static_cast<int32_t>(segments_[cover.primary[v]]->id);
  }
  for (size_t m = 0; m < cover.m_vertex.size(); ++m) {
    const uint32_t v = cover.m_vertex[m];
    if (cover.primary[v] == static_cast<int32_t>(cover.m_segment[m])) continue;
    out.overlap_vertices.push_back(v);
    out.overlap_segments.push_back(segments_[cover.m_segment[m]]->id);
    out.overlap_weights.push_back(
        static_cast<float>(std::clamp(1.0 - static_cast<double>(cover.m_distance[m]) / epsilon_, 0.0, 1.0)));
  }
  s.overlaps = out.overlap_vertices.size();
  s.diameter_rays = frame->diameter_rays();
  report(frame.get());
  return out;
}

}  // namespace hullcast::tracking
