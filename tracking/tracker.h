// Online coherent segments (thesis §3): segments found once by the static
// convex segmentation (§2.4–2.5, tracking/convex_segmentation.h) are followed
// from frame to frame by rigid ICP per segment (§3.3.1, tracking/segment_icp.h)
// instead of being re-segmented, so their ids stay stable. A segment's points
// farther than ε from the new mesh are lost in that frame (§3.3.2, eq. 3.2);
// its reliability is the share not lost. Each vertex of the new mesh takes
// the id of the nearest tracked (not lost) point within ε (the ε-cover, §3.4);
// when too much of the mesh is uncovered (a new actor, a released prop), the
// mesh is segmented again and the segments that lie mostly on uncovered
// vertices are added with new ids. Segments that stay unreliable for several
// frames are retired.
//
// Pure computation: no sockets (tracking/track_service.h is the socket edge).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/ids.h"
#include "core/mesh.h"
#include "core/rigid3.h"
#include "core/status.h"
#include "tracking/convex_segmentation.h"
#include "tracking/segment_icp.h"

namespace hullcast::tracking {

inline constexpr int32_t kNoTrackedSegment = -1;

struct TrackerOptions {
  SegmentationOptions segmentation;  // static segmentation of first / uncovered frames
  IcpOptions icp;                    // its max_pair_distance 0 = max_pair_epsilons × ε
  // ε (metres) for lost points and the cover. 0 = the ε of the first
  // segmentation (3 × its average edge length, §2.5.1), kept for the sequence.
  double epsilon = 0.0;
  // ICP pairs farther apart than this many ε are rejected (when icp.max_pair_distance is 0).
  double max_pair_epsilons = 3.0;
  // Seed points kept per segment (evenly subsampled): bounds the ICP cost per frame.
  size_t max_points_per_segment = 400;
  // Re-segment when more than this share of the mesh's vertices is uncovered.
  double resegment_uncovered_share = 0.15;
  // A new segment is added only when at least this share of its vertices is uncovered.
  double new_segment_uncovered_share = 0.5;
  // A segment whose reliability stays below `retire_reliability` for
  // `retire_after_frames` consecutive frames is retired (the part is gone).
  double retire_reliability = 0.3;
  int retire_after_frames = 5;
  // Meshes with fewer vertices / faces are degenerate: a warning, no update.
  size_t min_vertices = 20;
  size_t min_faces = 12;
  Status Validate() const;
};

// One live segment as reported for a frame.
struct TrackedSegment {
  uint32_t id = 0;
  double reliability = 1.0;          // share of its seed points not lost in this frame
  Rigid3d frame_from_seed;           // this frame's pose of the seed frame's points
  FrameId seed_frame_id{0};
  size_t vertex_count = 0;           // vertices of this frame whose primary segment it is
  bool born_this_frame = false;
  double icp_rms = 0.0;
  bool icp_ok = true;
};

struct TrackerSummary {
  FrameId frame_id{0};
  size_t vertices = 0, faces = 0;
  size_t live_segments = 0, new_segments = 0, retired_segments = 0;
  size_t uncovered_vertices = 0;   // after adding new segments
  bool resegmented = false;
  bool degenerate = false;         // the mesh was skipped (see warnings)
  double epsilon = 0.0;
  double ms_icp = 0.0, ms_cover = 0.0, ms_segment = 0.0, ms_total = 0.0;
  std::vector<std::string> warnings;
  std::string ToString() const;
};

struct TrackerFrame {
  std::vector<TrackedSegment> segments;  // live segments, by id
  std::vector<int32_t> primary;          // per mesh vertex: segment id, or kNoTrackedSegment
  TrackerSummary summary;
};

class Tracker {
 public:
  // Options must be valid (Create checks them).
  static Result<Tracker> Create(const TrackerOptions& options);

  // Tracks one mesh. Never fails on bad geometry: a degenerate mesh gives a
  // warning in the summary and the live segments are carried unchanged.
  TrackerFrame Track(const TriangleMesh& mesh, FrameId frame_id);

  size_t live_segments() const { return segments_.size(); }
  double epsilon() const { return epsilon_; }
  const TrackerOptions& options() const { return options_; }

 private:
  explicit Tracker(const TrackerOptions& options) : options_(options) {}

  struct LiveSegment {
    uint32_t id = 0;
    FrameId seed_frame_id{0};
    std::vector<Eigen::Vector3d> seed_points, seed_normals;
    Rigid3d frame_from_seed;
    Rigid3d last_motion;  // previous frame → this frame, for a constant-velocity prediction
    double reliability = 1.0;
    int unreliable_frames = 0;
    double icp_rms = 0.0;
    bool icp_ok = true;
    bool born_this_frame = false;
  };

  TrackerOptions options_;
  std::vector<LiveSegment> segments_;
  uint32_t next_id_ = 0;
  double epsilon_ = 0.0;
};

}  // namespace hullcast::tracking
