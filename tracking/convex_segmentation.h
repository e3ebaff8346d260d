// Static convex segmentation by visibility (§2.4–2.5, Algorithm 1 of the
// thesis; Varanasi & Boyer 2010). The mesh is simplified to a target edge
// length (ε = 3 × its average edge length, §2.5.1), interior points and the
// medial graph are built (§2.4.1), and viewpoints taken in order of geodesic
// eccentricity (protrusions first, §2.5.2) each grow a visible volume (§2.4.2)
// that is decomposed into approximately convex segments (§2.4.3) by tips,
// tip compatibility (bridges deeper than ε outside the surface), recursion
// from the tips and the leftover stub. Segments are vertex sets and may
// overlap; every vertex ends up in at least one, and each gets a primary one.
//
// Segments are returned on the input mesh's vertices, with their medial nodes'
// positions, so the temporal part (§3: ICP per segment, the ε-cover) can work
// from one frame's result without re-running this one.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/ids.h"
#include "core/mesh.h"
#include "core/status.h"
#include "tracking/interior_points.h"
#include "tracking/medial_graph.h"
#include "tracking/simplify.h"
#include "tracking/visible_volume.h"

namespace hullcast::tracking {

struct SegmentationOptions {
  // Edge length of the remeshed mesh (metres). 0 = the edge length of an
  // equilateral mesh of `target_vertices` vertices with the input's surface
  // area; the isotropic remeshing lands at 0.7–0.9× that many vertices
  // (≈ 1,700 for one actor's EPVH hull: edges ≈ 3.8 cm, ε ≈ 0.11 m for a
  // 1.8 m figure, below the depth of an elbow or armpit concavity).
  double target_edge_length = 0.0;
  size_t target_vertices = 2300;
  // ε = epsilon_factor × average edge length of the simplified mesh (§2.5.1);
  // `epsilon` > 0 fixes it instead (one ε for a whole sequence).
  double epsilon_factor = 3.0;
  double epsilon = 0.0;
  // Isotropic remeshing (split / collapse / flip / smooth) of the input to the
  // target edge length: EPVH hulls are long thin triangles (§2.5.1 simplifies
  // first; here the simplification also regularises). Its
  // target_edge_length is set from the above.
  RemeshOptions remesh;
  InteriorPointOptions interior;
  MedialGraphOptions medial;
  VisibleVolumeOptions visibility;
  // Ray hits within this many average edge lengths of a ring vertex are
  // ignored (the faces around the vertex, grazing rays at its rim).
  double visibility_margin_edges = 0.3;
  // A visible volume whose extent is below this many ε is rejected (§2.4.2).
  double min_extent_epsilons = 1.0;
  // Recursion levels of the decomposition (§2.4.3; deeper cases are "extremely rare").
  int max_depth = 3;
  // Ring vertices per tip tried as bridge end points in the compatibility test.
  int bridge_ring_samples = 4;
  // A new segment that shares this share of its medial nodes with an earlier
  // segment repeats it and is dropped (the recursion re-finds limbs already found).
  double duplicate_overlap = 0.75;
  // Static form of the greedy cover of §3.4: segments are taken smallest
  // first and one whose vertices are already covered by the accepted ones for
  // at least this share is a repetition (a thick core seen together with a
  // limb that an earlier viewpoint already took) and is dropped.
  double cover_overlap = 0.6;
  // Patch centres for the geodesic eccentricity.
  int eccentricity_samples = 24;
  // Upper bound on viewpoints (Algorithm 1 iterations): a guard for noisy input.
  size_t max_viewpoints = 400;
  Status Validate() const;
};

enum class SegmentKind {
  kConvexVolume,  // a whole visible volume whose tips are all compatible
  kTipVolume,     // grown from a tip inside a non-convex parent volume
  kStub,          // what a non-convex volume leaves once its tips are taken
  kComponent,     // a connected piece no visible volume reached (tiny object)
};
const char* SegmentKindName(SegmentKind kind);

struct Segment {
  std::vector<VertexId> vertices;  // input-mesh vertices, sorted (segments may overlap)
  std::vector<Eigen::Vector3d> medial_points;  // its interior (medial) points
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();  // of its vertices
  double extent = 0.0;                                // approximate diameter
  SegmentKind kind = SegmentKind::kConvexVolume;
  int depth = 0;  // recursion level it was found at
};

struct SegmentationSummary {
  size_t input_vertices = 0, input_faces = 0;
  size_t simplified_vertices = 0, simplified_faces = 0, collapses = 0, splits = 0, flips = 0;
  size_t components = 0;
  size_t medial_nodes = 0, medial_edges = 0;
  size_t viewpoints = 0, rejected_volumes = 0, duplicates = 0, covered_repeats = 0, tip_volumes = 0;
  size_t segments = 0;
  size_t rays = 0;           // visibility rays (interior-point rays not counted)
  size_t filled_vertices = 0;  // simplified vertices no segment reached, given their nearest segment
  double average_edge_length = 0.0;  // of the simplified mesh
  double epsilon = 0.0;
  // Wall-clock milliseconds per stage. ms_segment is the visible volumes and
  // their decomposition together; ms_visibility sums the time spent growing
  // volumes (rays included) on both threads (the viewpoint volumes are grown
  // on a second thread while the previous one is decomposed, so it may
  // overlap ms_decompose); ms_decompose = ms_segment minus this thread's
  // share of growing (tips, compatibility, recursion, cover and the vertex
  // assignment).
  double ms_simplify = 0.0, ms_interior = 0.0, ms_graph = 0.0, ms_segment = 0.0, ms_total = 0.0;
  double ms_visibility = 0.0, ms_decompose = 0.0;
  // Thread CPU milliseconds of the same stages (the calling thread's; for
  // cpu_ms_visibility, of whichever thread grew the volume): the figure to
  // compare on a shared machine, where wall time includes waiting.
  double cpu_ms_simplify = 0.0, cpu_ms_interior = 0.0, cpu_ms_graph = 0.0, cpu_ms_visibility = 0.0,
         cpu_ms_decompose = 0.0, cpu_ms_total = 0.0;
  std::vector<std::string> warnings;  // degenerate input and guards that fired
  std::string ToString() const;
};

struct SegmentationResult {
  std::vector<Segment> segments;
  std::vector<int32_t> primary;  // per input vertex: index into `segments`, -1 only when there are none
  SegmentationSummary summary;
};

// Never fails on bad geometry (holes, several objects, non-manifold faces, an
// empty mesh): those give warnings and the best result possible. Fails only
// on invalid options.
Result<SegmentationResult> SegmentConvex(const TriangleMesh& mesh, const SegmentationOptions& options = {});

}  // namespace hullcast::tracking
