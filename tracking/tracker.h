// Online coherent segments: the ε-cover of a mesh sequence maintained over a
// sliding window of recent frames (thesis §3.2–3.4, issue 7).
//
// The thesis builds the cover offline: segment a few frames (§2), track every
// segment through the whole sequence by ICP (§3.3.1), prune points that are
// lost often and discard segments that lose a large share (§3.3.2), then take
// segments smallest first, skipping repetitions, until every vertex of every
// frame is within ε of one (§3.4, equation 3.1). Live, the sequence is not
// known in advance, so the same steps run incrementally:
//  1. every live segment is registered to the new frame by ICP from a
//     constant-velocity prediction, rejecting pairs with discrepant normals,
//     shape diameter or eccentricity (tracking/segment_icp.h,
//     tracking/frame_features.h); its points farther than ε from the mesh are
//     lost in this frame (eq. 3.2) and its reliability is the share not lost;
//     points lost in most frames of the window are pruned;
//  2. segments unreliable for `retire_after_frames` frames (the part is gone)
//     or repetitions of a smaller segment throughout the window (the greedy
//     cover of §3.4.1 over the window) are retired;
//  3. each vertex takes the nearest segment within ε (its primary one) and
//     every other segment within ε (overlaps); every few frames, and on a
//     frame with a large uncovered region, the frame's static cut (§2) is
//     overlaid on the live segments' regions: a segment the cut confirms
//     keeps its id and shrinks to the confirmed cell, one it does not is
//     retired, and what no kept cell holds becomes new segments (§3.3.2's
//     refinement with the frame's own segmentation as the evidence);
//  4. vertices not within ε of any segment: a connected uncovered region of
//     `region_min_vertices` or more (a new actor, a released prop, a part the
//     tracking lost) triggers the static segmentation (§2) of the frame, whose
//     segments over the region are added greedily, smallest first, skipping
//     repetitions of accepted segments (§3.4.1) until the region is covered
//     (§3.4.2); the few vertices left join the nearest segment within
//     `adopt_epsilons` × ε (the segment's point set grows, in seed
//     coordinates) or, farther away, form a small patch segment of their own.
//     So every vertex of every (non-degenerate) frame is within ε of a live
//     segment: equation 3.1 holds frame by frame.
// Segment ids are never reused; a segment keeps its id while it lives.
//
// Pure computation: no sockets (tracking/track_service.h is the socket edge).
#pragma once

#include <cstdint>
#include <deque>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/ids.h"
#include "core/mesh.h"
#include "core/rigid3.h"
#include "core/status.h"
#include "tracking/convex_segmentation.h"
#include "tracking/frame_features.h"
#include "tracking/segment_icp.h"

namespace hullcast::tracking {

inline constexpr int32_t kNoTrackedSegment = -1;

// ICP defaults for frame-to-frame registration: from a constant-velocity
// prediction a segment converges in a few iterations; the cap bounds the
// cost per frame (issue 7: 10 ms for the whole update).
IcpOptions DefaultTrackerIcp();

struct TrackerOptions {
  SegmentationOptions segmentation;  // static segmentation of uncovered regions
  IcpOptions icp = DefaultTrackerIcp();  // its max_pair_distance 0 = max_pair_epsilons × ε
  FrameFeatureOptions features;      // shape diameter / eccentricity for pair rejection
  // ε (metres) for lost points and the cover. 0 = the ε of the first
  // segmentation (3 × its average edge length, §2.5.1), kept for the sequence.
  double epsilon = 0.0;
  // ICP pairs farther apart than this many ε are rejected (when icp.max_pair_distance is 0).
  double max_pair_epsilons = 2.0;
  // Points kept per segment (evenly subsampled at birth): its spatial extent
  // for the cover. 150 points over a limb of a 5k-vertex hull are about two
  // edge lengths apart, well inside ε (three edge lengths of the simplified mesh).
  size_t max_points_per_segment = 150;
  // Of those, points used by ICP (evenly subsampled): bounds the cost per frame.
  size_t icp_points_per_segment = 60;
  // Frames of the sliding window: point pruning, repetition and segment size look this far back.
  int window_frames = 10;
  // A point lost in at least this share of the window's frames is pruned (§3.3.2).
  double prune_lost_share = 0.6;
  // A connected uncovered region of this many vertices triggers segmentation.
  size_t region_min_vertices = 25;
  // A segmentation candidate with at least this share of its vertices within ε
  // of one accepted segment repeats it and is skipped (§3.4.1).
  double candidate_repeat_overlap = 0.5;
  // A live segment with at least this share of its members within ε of one
  // smaller live segment in every frame of the window is a repetition: retired.
  double repeat_overlap = 0.9;
  // Uncovered vertices this close (in ε) to a segment's points join it.
  double adopt_epsilons = 2.5;
  // A segment whose reliability stays below `retire_reliability` for
  // `retire_after_frames` consecutive frames is retired (the part is gone).
  double retire_reliability = 0.3;
  int retire_after_frames = 5;
  // Every `refresh_frames` frames (0 = never) the frame is segmented (§2)
  // and the live segments are checked against its cut. With
  // `refresh_overlay` (the default) the two partitions of the frame — the
  // live segments' primary regions and the static segments' primary
  // regions — are overlaid: each static segment is matched one to one with
  // the live segment whose primary region it shares most (shared / union ≥
  // refresh_match_overlap, best first); a matched live segment keeps its id
  // when the shared cell holds at least `refresh_overlay_keep` of its region
  // and its point set becomes that cell (it shrinks to what the frame's cut
  // confirms and never grows across a static boundary: a segment refined by
  // the sequence, §3.3.2, is not undone by one frame that merges parts);
  // otherwise it is retired (the cut no longer shows the part it stood for:
  // a segment that slid or straddles two parts). The vertices of a static
  // region that no kept cell holds form new segments, one per connected
  // piece of at least `region_min_vertices` and `refresh_overlay_new` of the
  // region; smaller pieces are left to the cover (adoption).
  // Without `refresh_overlay` a matched segment takes the whole static
  // segment as its point set and unmatched live segments are retired after
  // `refresh_retire_after` refreshes (the options below).
  // Measured on the simulator's dance and handshake through EPVH hulls (200
  // frames each, hulls of main as of 84006a9 in their generated vertex order):
  // see tests/integration/tracking_eval/tracking_eval_test.cc. Without
  // refresh_on_uncovered: every 5 frames, keep 0.7, new 0.3 gave the dance
  // coherence 0.911 at Rand 0.9345 (ids 357); every 7 frames 0.869 (ids
  // 287); keep 0.5 0.882 (a re-cut segment keeps the id of a neighbouring
  // part); keep 0.8 0.919 but Rand fell to the baseline's (0.931); new 0.15
  // Rand 0.9358 but 20 % more ids. Replacing point sets (refresh_overlay
  // false, every 7 frames) gave coherence 0.846 and Rand 0.928 (below the
  // baseline's 0.931).
  int refresh_frames = 5;
  double refresh_match_overlap = 0.5;
  bool refresh_overlay = true;
  double refresh_overlay_keep = 0.7;
  double refresh_overlay_new = 0.3;
  // A frame with an uncovered region of region_min_vertices or more (it is
  // segmented for new segments anyway) is refreshed too.
  bool refresh_on_uncovered = true;
  int refresh_retire_after = 1;
  // Without refresh_overlay: an unmatched live segment whose primary region
  // lies inside one static segment for at least this share is not retired
  // (0 = off). Measured: 0.8 raises the dance's Rand index to 0.935 but its
  // coherence falls to 0.85 (the kept segments slide over the merged parts).
  double refresh_keep_contained = 0.0;
  // Without refresh_overlay: leftover live and static segments that are each
  // other's best match with at least this score are matched too (>=
  // refresh_match_overlap = off). Measured: 0.3-0.45 cut the ids by a third
  // but coherence falls to 0.83-0.89 on the dance, so off.
  double refresh_mutual_overlap = 1.0;
  // Report each segment's points in frame coordinates (TrackedSegment::points).
  bool report_points = false;
  // Meshes with fewer vertices / faces are degenerate: a warning, no update.
  size_t min_vertices = 20;
  size_t min_faces = 12;
  Status Validate() const;
};

// One live segment as reported for a frame.
struct TrackedSegment {
  uint32_t id = 0;
  double reliability = 1.0;          // share of its points not lost in this frame
  Rigid3d frame_from_seed;           // this frame's pose of the seed frame's points
  FrameId seed_frame_id{0};
  SegmentKind kind = SegmentKind::kConvexVolume;  // kComponent for a patch of uncovered vertices
  size_t vertex_count = 0;           // vertices of this frame whose primary segment it is
  size_t member_count = 0;           // vertices of this frame within ε of it (primary or overlap)
  size_t window_size = 0;            // member_count summed over the window (§3.3.2 "size")
  size_t points = 0;                 // points in its set (seed coordinates)
  bool born_this_frame = false;
  double icp_rms = 0.0;
  bool icp_ok = true;
  // Present when TrackerOptions::report_points: its points in this frame, their
  // stable point ids within the segment, and the nearest mesh vertex of each
  // (UINT32_MAX when lost: farther than ε).
  std::vector<Eigen::Vector3d> point_positions;
  std::vector<uint32_t> point_ids;
  std::vector<uint32_t> point_vertices;
};

struct TrackerSummary {
  FrameId frame_id{0};
  size_t vertices = 0, faces = 0;
  size_t live_segments = 0, new_segments = 0, retired_segments = 0, repetitions_retired = 0;
  size_t patch_segments = 0;       // of new_segments: patches of uncovered vertices
  size_t uncovered_before = 0;     // vertices not within ε of a live segment after ICP
  size_t uncovered_vertices = 0;   // after new segments and adoption (0 unless degenerate)
  size_t adopted_vertices = 0;     // joined the nearest segment
  size_t pruned_points = 0;
  size_t refreshed_segments = 0;   // point sets renewed from this frame's segmentation
  size_t drift_retired = 0;        // of retired_segments: unmatched at refreshes
  size_t overlaps = 0;             // (vertex, segment) memberships beyond the primary one
  size_t icp_failures = 0;
  size_t feature_rejected_pairs = 0;
  size_t diameter_rays = 0;
  bool resegmented = false;
  bool degenerate = false;         // the mesh was skipped (see warnings)
  double epsilon = 0.0;
  double ms_features = 0.0, ms_icp = 0.0, ms_cover = 0.0, ms_segment = 0.0, ms_total = 0.0;
  std::vector<std::string> warnings;
  std::string ToString() const;
};

struct TrackerFrame {
  std::vector<TrackedSegment> segments;  // live segments, by id
  std::vector<int32_t> primary;          // per mesh vertex: segment id, or kNoTrackedSegment
  // Memberships beyond the primary one (parallel arrays): vertex, segment id,
  // weight 1 − distance / ε.
  std::vector<uint32_t> overlap_vertices, overlap_segments;
  std::vector<float> overlap_weights;
  TrackerSummary summary;
};

class Tracker {
 public:
  // Options must be valid (Create checks them).
  static Result<Tracker> Create(const TrackerOptions& options);
  ~Tracker();
  Tracker(Tracker&&) noexcept;
  Tracker& operator=(Tracker&&) noexcept;

  // Tracks one mesh. Never fails on bad geometry: a degenerate mesh gives a
  // warning in the summary and the live segments are carried unchanged.
  TrackerFrame Track(const TriangleMesh& mesh, FrameId frame_id);

  size_t live_segments() const { return segments_.size(); }
  double epsilon() const { return epsilon_; }
  const TrackerOptions& options() const { return options_; }
  // Pose history of a live segment over the window, oldest first (frame, frame_from_seed).
  std::vector<std::pair<FrameId, Rigid3d>> History(uint32_t id) const;
  // Centroid of a live segment's points in seed coordinates (zero when unknown).
  Eigen::Vector3d SeedCentroid(uint32_t id) const;

  struct LiveSegment;  // defined in tracker.cc

 private:
  explicit Tracker(const TrackerOptions& options);

  struct Cover;
  void ComputeCover(const FrameGeometry& frame, Cover* cover) const;
  void Refresh(const FrameGeometry& frame, const SegmentationResult& segmentation, FrameId frame_id, Cover* cover,
               TrackerSummary* summary);
  // Drops the segments flagged in `retire` (indices into segments_), counted as drift retirements.
  void RetireAtRefresh(const std::vector<uint8_t>& retire, TrackerSummary* summary);
  void RefreshOverlay(const FrameGeometry& frame, const SegmentationResult& segmentation, FrameId frame_id,
                      const Cover& cover, TrackerSummary* summary);
  // `static_primary` (per vertex) and `label`: the vertices whose primary
  // static segment is `label` are the segment's core (null: all are).
  void AddSegment(const FrameGeometry& frame, const std::vector<uint32_t>& vertices, SegmentKind kind,
                  FrameId frame_id, const std::vector<int32_t>* static_primary, int32_t label);

  TrackerOptions options_;
  std::vector<std::unique_ptr<LiveSegment>> segments_;
  uint32_t next_id_ = 0;
  double epsilon_ = 0.0;
  int frames_since_segmentation_ = 0;
};

}  // namespace hullcast::tracking
