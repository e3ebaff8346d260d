#include "tracking/tracker.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/clock.h"
#include "tracking/point_index.h"

namespace hullcast::tracking {

Status TrackerOptions::Validate() const {
  HC_RETURN_IF_ERROR(segmentation.Validate());
  HC_RETURN_IF_ERROR(icp.Validate());
  auto share = [](double v) { return std::isfinite(v) && v >= 0.0 && v <= 1.0; };
  if (!std::isfinite(epsilon) || epsilon < 0.0) return InvalidArgumentError("tracker: epsilon must be >= 0");
  if (!std::isfinite(max_pair_epsilons) || max_pair_epsilons <= 0.0) {
    return InvalidArgumentError("tracker: max_pair_epsilons must be > 0");
  }
  if (max_points_per_segment < icp.min_pairs) {
    return InvalidArgumentError("tracker: max_points_per_segment must be >= icp.min_pairs");
  }
  if (!share(resegment_uncovered_share)) return InvalidArgumentError("tracker: resegment_uncovered_share not in [0,1]");
  if (!share(new_segment_uncovered_share)) {
    return InvalidArgumentError("tracker: new_segment_uncovered_share not in [0,1]");
  }
  if (!share(retire_reliability)) return InvalidArgumentError("tracker: retire_reliability not in [0,1]");
  if (retire_after_frames < 1) return InvalidArgumentError("tracker: retire_after_frames must be >= 1");
  if (min_vertices < 4 || min_faces < 4) return InvalidArgumentError("tracker: min_vertices and min_faces must be >= 4");
  return Status();
}

std::string TrackerSummary::ToString() const {
  std::ostringstream o;
  o << "frame " << frame_id.value << ": " << vertices << " vertices, " << live_segments << " segments (+"
    << new_segments << " new, -" << retired_segments << " retired), " << uncovered_vertices << " uncovered"
    << (resegmented ? ", resegmented" : "") << (degenerate ? ", degenerate" : "") << ", eps " << epsilon
    << ", ms icp " << ms_icp << " cover " << ms_cover << " segment " << ms_segment << " total " << ms_total;
  for (const auto& w : warnings) o << "; warning: " << w;
  return o.str();
}

Result<Tracker> Tracker::Create(const TrackerOptions& options) {
  HC_RETURN_IF_ERROR(options.Validate());
  return Tracker(options);
}

namespace {

double Ms(const Stopwatch& w) { return w.ElapsedMs(); }

// Evenly spaced subset of `ids` of at most `max_count` entries.
std::vector<uint32_t> Subsample(const std::vector<uint32_t>& ids, size_t max_count) {
  if (ids.size() <= max_count) return ids;
  std::vector<uint32_t> out;
  out.reserve(max_count);
  const double step = static_cast<double>(ids.size()) / static_cast<double>(max_count);
  for (size_t i = 0; i < max_count; ++i) out.push_back(ids[static_cast<size_t>(i * step)]);
  return out;
}

}  // namespace

TrackerFrame Tracker::Track(const TriangleMesh& input, FrameId frame_id) {
  Stopwatch total;
  TrackerFrame out;
  TrackerSummary& s = out.summary;
  s.frame_id = frame_id;
  s.vertices = input.num_vertices();
  s.faces = input.num_faces();
  out.primary.assign(input.num_vertices(), kNoTrackedSegment);

  auto report = [&] {
    for (const auto& seg : segments_) {
      TrackedSegment t;
      t.id = seg.id;
      t.reliability = seg.reliability;
      t.frame_from_seed = seg.frame_from_seed;
      t.seed_frame_id = seg.seed_frame_id;
      t.born_this_frame = seg.born_this_frame;
      t.icp_rms = seg.icp_rms;
      t.icp_ok = seg.icp_ok;
      out.segments.push_back(t);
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
    for (auto& seg : segments_) seg.born_this_frame = false;
    report();
    return out;
  }
  const TopologyReport topo = AnalyzeTopology(input);
  if (!topo.manifold || !topo.closed) {
    s.warnings.push_back("mesh is not a closed manifold (" + topo.ToString() + "): tracking it anyway");
  }

  TriangleMesh mesh_copy;
  const TriangleMesh* mesh = &input;
  if (!input.has_normals()) {
    mesh_copy = input;
    mesh_copy.ComputeVertexNormals();
    mesh = &mesh_copy;
  }
  const auto& positions = mesh->positions;
  const auto& normals = mesh->normals;
  const PointIndex mesh_index(positions);

  // 1. Update each live segment by ICP from its predicted pose (§3.3.1), then
  //    its lost points and reliability (§3.3.2).
  Stopwatch icp_watch;
  std::vector<std::vector<uint8_t>> lost(segments_.size());
  if (epsilon_ > 0.0) {
    IcpOptions icp = options_.icp;
    if (icp.max_pair_distance == 0.0) icp.max_pair_distance = options_.max_pair_epsilons * epsilon_;
    for (size_t i = 0; i < segments_.size(); ++i) {
      LiveSegment& seg = segments_[i];
      seg.born_this_frame = false;
      // Constant-velocity prediction: the last frame-to-frame motion again.
      const Rigid3d predicted = seg.last_motion * seg.frame_from_seed;
      auto aligned =
          AlignSegment(seg.seed_points, seg.seed_normals, positions, normals, mesh_index, predicted, icp);
      if (!aligned.ok()) {
        // Retry from the last pose (the prediction may have overshot a stop).
        aligned = AlignSegment(seg.seed_points, seg.seed_normals, positions, normals, mesh_index, seg.frame_from_seed,
                               icp);
      }
      if (aligned.ok()) {
        seg.last_motion = aligned->target_from_source * seg.frame_from_seed.Inverse();
        seg.frame_from_seed = aligned->target_from_source;
        seg.icp_rms = aligned->rms;
        seg.icp_ok = true;
      } else {
        seg.icp_ok = false;
        seg.last_motion = Rigid3d();
      }
      lost[i] = LostPoints(seg.seed_points, seg.frame_from_seed, mesh_index, epsilon_);
      const size_t n_lost = static_cast<size_t>(std::count(lost[i].begin(), lost[i].end(), uint8_t{1}));
      seg.reliability =
          seg.seed_points.empty() ? 0.0 : 1.0 - static_cast<double>(n_lost) / static_cast<double>(seg.seed_points.size());
    }
  }
  s.ms_icp = Ms(icp_watch);

  // 2. The ε-cover: each vertex takes the segment of the nearest tracked point
  //    within ε (§3.4).
  Stopwatch cover_watch;
  size_t uncovered = positions.size();
  if (!segments_.empty()) {
    std::vector<Eigen::Vector3d> tracked;
    std::vector<uint32_t> owner;
    for (size_t i = 0; i < segments_.size(); ++i) {
      const LiveSegment& seg = segments_[i];
      for (size_t k = 0; k < seg.seed_points.size(); ++k) {
        if (lost[i][k]) continue;
        tracked.push_back(seg.frame_from_seed * seg.seed_points[k]);
        owner.push_back(seg.id);
      }
    }
    if (!tracked.empty()) {
      const PointIndex tracked_index(tracked);
      const double eps_sq = epsilon_ * epsilon_;
      uncovered = 0;
      for (size_t v = 0; v < positions.size(); ++v) {
        double d_sq = 0.0;
        const uint32_t k = tracked_index.Nearest(positions[v], &d_sq);
        if (k != UINT32_MAX && d_sq <= eps_sq) {
          out.primary[v] = static_cast<int32_t>(owner[k]);
        } else {
          ++uncovered;
        }
      }
    }
  }
  s.ms_cover = Ms(cover_watch);

  // 3. Too much uncovered (or nothing tracked yet): segment this mesh and add
  //    the segments that lie mostly on uncovered vertices, with new ids.
  const double uncovered_share =
      positions.empty() ? 0.0 : static_cast<double>(uncovered) / static_cast<double>(positions.size());
  if (segments_.empty() || uncovered_share > options_.resegment_uncovered_share) {
    Stopwatch seg_watch;
    s.resegmented = true;
    SegmentationOptions seg_options = options_.segmentation;
    if (epsilon_ > 0.0 && seg_options.epsilon == 0.0) seg_options.epsilon = epsilon_;
    auto segmentation = SegmentConvex(*mesh, seg_options);
    if (!segmentation.ok()) {
      s.warnings.push_back("segmentation failed: " + segmentation.status().ToString());
    } else {
      for (const auto& w : segmentation->summary.warnings) s.warnings.push_back("segmentation: " + w);
      if (epsilon_ == 0.0) {
        epsilon_ = options_.epsilon > 0.0 ? options_.epsilon : segmentation->summary.epsilon;
        if (!(epsilon_ > 0.0)) epsilon_ = 3.0 * mesh->AverageEdgeLength();
      }
      const std::vector<int32_t> before = out.primary;
      for (size_t si = 0; si < segmentation->segments.size(); ++si) {
        const Segment& sg = segmentation->segments[si];
        std::vector<uint32_t> free_ids;
        for (const VertexId v : sg.vertices) {
          if (before[v.value] == kNoTrackedSegment) free_ids.push_back(v.value);
        }
        if (sg.vertices.empty() ||
            static_cast<double>(free_ids.size()) <
                options_.new_segment_uncovered_share * static_cast<double>(sg.vertices.size()) ||
            free_ids.size() < options_.icp.min_pairs) {
          continue;
        }
        LiveSegment seg;
        seg.id = next_id_++;
        seg.seed_frame_id = frame_id;
        seg.born_this_frame = true;
        // Seed points: all the segment's vertices (the part as seen now), subsampled.
        std::vector<uint32_t> all;
        for (const VertexId v : sg.vertices) all.push_back(v.value);
        for (const uint32_t v : Subsample(all, options_.max_points_per_segment)) {
          seg.seed_points.push_back(positions[v]);
          seg.seed_normals.push_back(normals[v]);
        }
        // Uncovered vertices whose primary static segment this is take the new id.
        for (const uint32_t v : free_ids) {
          if (out.primary[v] == kNoTrackedSegment && segmentation->primary[v] == static_cast<int32_t>(si)) {
            out.primary[v] = static_cast<int32_t>(seg.id);
          }
        }
        segments_.push_back(std::move(seg));
        ++s.new_segments;
      }
    }
    s.ms_segment = Ms(seg_watch);
  }
  s.uncovered_vertices =
      static_cast<size_t>(std::count(out.primary.begin(), out.primary.end(), kNoTrackedSegment));

  // 4. Retire segments unreliable for too long (the part left the scene).
  for (auto it = segments_.begin(); it != segments_.end();) {
    if (!it->born_this_frame && it->reliability < options_.retire_reliability) {
      if (++it->unreliable_frames >= options_.retire_after_frames) {
        it = segments_.erase(it);
        ++s.retired_segments;
        continue;
      }
    } else {
      it->unreliable_frames = 0;
    }
    ++it;
  }
  // Vertices of a retired segment become uncovered.
  if (s.retired_segments > 0) {
    for (auto& p : out.primary) {
      if (p == kNoTrackedSegment) continue;
      const bool alive = std::any_of(segments_.begin(), segments_.end(),
                                     [&](const LiveSegment& g) { return g.id == static_cast<uint32_t>(p); });
      if (!alive) p = kNoTrackedSegment;
    }
    s.uncovered_vertices =
        static_cast<size_t>(std::count(out.primary.begin(), out.primary.end(), kNoTrackedSegment));
  }
  report();
  return out;
}

}  // namespace hullcast::tracking
