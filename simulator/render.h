// Embree ray casting of the studio (issue 3): primary rays in 4×4 packets
// (rtcIntersect16) against the posed actors and props, the stage (floor and
// cylinder backdrop) intersected analytically, shadow rays (rtcOccluded16)
// toward the key light for every lit point whose shadow ray can reach the
// actors' bounding box. The actors' BVH is rebuilt per frame; the stage needs
// none. Parallel over cameras and row blocks with oneTBB. Rays only where an
// actor or its shadow may be: the rest of a view is the precomputed stage,
// and exposure + noise run over whole rows (render_expose.h, AVX-512).
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include <embree3/rtcore.h>
#include <Eigen/Core>

#include "core/camera.h"
#include "simulator/scene.h"
#include "simulator/studio.h"

namespace hullcast::sim {

// Which directions from the key light can reach an actor at one instant: a
// cube map around the light (6 faces of kRes × kRes cells, central projection
// per face), a cell set when the projection of some part's bounding box
// overlaps it. A stage point's shadow ray runs along a fixed direction (the
// stage is static), so its cell is precomputed, and a point whose cell is
// clear cannot be shadowed: its shadow ray is not cast (the answer would be
// "unoccluded"). Conservative by construction, so the image does not change.
struct LightCells {
  static constexpr int kRes = 64;
  std::vector<uint8_t> set = std::vector<uint8_t>(6 * kRes * kRes, 0);
  // The cell of direction `u` from the light (any non-zero vector).
  static int CellOf(const Eigen::Vector3f& u);
};

// One posed instant ready for ray casting (immutable once built; shared by the
// threads that render its views).
struct FrameGeometry {
  RTCScene scene = nullptr;
  std::vector<float> normals;  // 3 per vertex, unit, area-weighted
  Eigen::Vector3f lo, hi;      // bounds of every actor and prop vertex
  // Bounds of the triangles of each part (grouped by the "part" label of a
  // triangle's first vertex; a triangle spanning parts widens its group's box):
  // much tighter than lo/hi together, for culling primary and shadow rays.
  std::vector<Eigen::Vector3f> group_lo, group_hi;
  LightCells light_cells;
  PosedScene posed;
  int64_t index = 0;
  ~FrameGeometry();
};

class Renderer {
 public:
  Renderer(const Scene& scene, const std::vector<Camera>& cameras, const SimOptions& options);
  ~Renderer();

  std::shared_ptr<const FrameGeometry> Build(int64_t index, PosedScene posed) const;
  // shade = false: mask only (no shading, no shadow rays, rgb untouched).
  // parallel = false renders on the calling thread only (a caller that runs
  // one view per thread already: nested parallel loops on a 2-core host only
  // add scheduling and idle spinning).
  void RenderView(const FrameGeometry& frame, int camera, bool shade, RenderedView* out, bool parallel = true) const;
  // All cameras of one frame in one parallel loop.
  void RenderAll(const FrameGeometry& frame, bool shade, std::vector<RenderedView>* out) const;

  // Baseline for the benchmark: the same image with one rtcIntersect1 /
  // rtcOccluded1 call per pixel on one thread, no packets and no culling.
  void RenderViewSingleRay(const FrameGeometry& frame, int camera, RenderedView* out) const;

 private:
  struct CameraData;
  // `tiles`: per 4×4 tile (row-major, ceil(w/4) per row) 1 when a primary ray
  // through it may hit an actor (TileMask).
  void RenderRows(const FrameGeometry& frame, int camera, bool shade, int y0, int y1, const std::vector<uint8_t>& tiles,
                  RenderedView* out) const;
  // Pixel rectangle [x0, x1) × [y0, y1) that holds the projection of the box
  // (the whole image when the box reaches behind the camera).
  void ScreenRect(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi, int camera, int rect[4]) const;
  void TileMask(const FrameGeometry& frame, int camera, std::vector<uint8_t>* tiles) const;
  // A precomputed-stage tile outside the actors' screen rectangles: can a lit
  // pixel of it be in an actor's shadow (its light cell is set)?
  static bool StageTileMayBeShadowed(const CameraData& cd, const uint8_t* light_set, int w, int tx, int ty, int y1);

  const Scene& scene_;
  std::vector<Camera> cameras_;
  SimOptions options_;
  RTCDevice device_ = nullptr;
  std::vector<uint32_t> indices_;  // 3 per face of the truth mesh
  std::vector<float> albedo_;      // 3 per vertex, 0..1
  std::vector<uint16_t> face_group_;  // per face: its group (FrameGeometry::group_lo)
  int num_groups_ = 0;
  std::vector<std::unique_ptr<CameraData>> camera_data_;
};

}  // namespace hullcast::sim
