// Embree ray casting of the studio (issue 3): primary rays in 4×4 packets
// (rtcIntersect16) against the posed actors and props, the stage (floor and
// cylinder backdrop) intersected analytically, shadow rays (rtcOccluded16)
// toward the key light for every lit point whose shadow ray can reach the
// actors' bounding box. The actors' BVH is rebuilt per frame; the stage needs
// none. Parallel over cameras and row blocks with oneTBB.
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

// One posed instant ready for ray casting (immutable once built; shared by the
// threads that render its views).
struct FrameGeometry {
  RTCScene scene = nullptr;
  std::vector<float> normals;  // 3 per vertex, unit, area-weighted
  Eigen::Vector3f lo, hi;      // bounds of every actor and prop vertex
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
  void RenderView(const FrameGeometry& frame, int camera, bool shade, RenderedView* out) const;
  // All cameras of one frame in one parallel loop.
  void RenderAll(const FrameGeometry& frame, bool shade, std::vector<RenderedView>* out) const;

  // Baseline for the benchmark: the same image with one rtcIntersect1 /
  // rtcOccluded1 call per pixel on one thread, no packets and no culling.
  void RenderViewSingleRay(const FrameGeometry& frame, int camera, RenderedView* out) const;

 private:
  struct CameraData;
  void RenderRows(const FrameGeometry& frame, int camera, bool shade, int y0, int y1, const int rect[4],
                  RenderedView* out) const;
  void ScreenRect(const FrameGeometry& frame, int camera, int rect[4]) const;

  const Scene& scene_;
  std::vector<Camera> cameras_;
  SimOptions options_;
  RTCDevice device_ = nullptr;
  std::vector<uint32_t> indices_;  // 3 per face of the truth mesh
  std::vector<float> albedo_;      // 3 per vertex, 0..1
  std::vector<std::unique_ptr<CameraData>> camera_data_;
};

}  // namespace hullcast::sim
