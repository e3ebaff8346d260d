// Mesh finishing (thesis §1.2.2; METHODS.md "Mesh finishing"): per-vertex
// colour as the median over the cameras that see the vertex, visibility by
// ray casting against the mesh itself with Embree 3.
#pragma once

#include <memory>
#include <string_view>
#include <vector>

#include <opencv2/core.hpp>

#include "core/camera.h"
#include "core/mesh.h"
#include "core/status.h"

namespace hullcast::recon {

// An Embree 3 scene of one triangle mesh for occlusion rays: visibility of
// vertices from cameras here, hull-silhouette queries in the tests.
// Thread-safe queries once created.
class MeshOccluder {
 public:
  static Result<std::unique_ptr<MeshOccluder>> Create(const TriangleMesh& mesh);
  ~MeshOccluder();
  // Does origin + t·direction meet the mesh for some t in [0, tfar]? `direction`
  // unit length; tfar may be infinity. Single precision (Embree).
  bool Occluded(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double tfar) const;

  MeshOccluder(const MeshOccluder&) = delete;
  MeshOccluder& operator=(const MeshOccluder&) = delete;

 private:
  struct Impl;
  explicit MeshOccluder(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

struct ColourOptions {
  // Rays start this far (× the mesh's bounding-box diagonal) off the surface
  // along the normal, so a vertex does not occlude itself.
  double offset_ratio = 1e-4;
  // Cameras behind the tangent plane do not see the vertex (grazing views
  // smear colours, and rim vertices sample the silhouette edge, mixing in the
  // background): require n · (C - x) > cos_min · |C - x|.
  double cos_min = 0.1;
  // Colour of vertices no camera sees.
  Rgb8 unseen_colour{128, 128, 128};
  bool parallel = true;

  Status Validate() const;
};

struct ColourSummary {
  size_t vertices = 0;
  size_t coloured = 0;  // seen by at least one camera
  size_t unseen = 0;
  size_t rays = 0;      // occlusion rays cast
  size_t occluded = 0;  // of which blocked
  double mean_views = 0;  // cameras per coloured vertex
  double ms = 0;
};

// `images[i]` is camera i's colour image (8-bit BGR as cv::imread gives, or
// Mono8), the size of the camera. Fills mesh.colors (and mesh.normals).
Result<ColourSummary> ColourVertices(TriangleMesh& mesh, const std::vector<Camera>& cameras,
                                     const std::vector<cv::Mat>& images, const ColourOptions& options = {});

// Colour images that come with live views (SilhouetteFrame.jpeg): the capture
// daemon sends each camera's image as a JPEG, optionally downscaled by an
// integer factor s with area averaging (capture/jpeg.h: cv::resize INTER_AREA to
// (w, h) = (W / s, H / s), integer division). Pixel u of the small image
// averages the full-size interval [u·W/w, (u + 1)·W/w) (the block of pixels
// s·u .. s·u + s − 1 when s divides W), whose centre is (u + 0.5)·W/w − 0.5, so
// u = (x + 0.5)·w/W − 0.5 for a full-size pixel coordinate x (pixel centres at
// integers, core/camera.h): the small image's camera is the full one with
// fx, skew scaled by w/W, fy by h/H, c' = (c + 0.5)·w/W − 0.5 (likewise y) and
// size (w, h). Lens distortion acts before K, so it is unchanged.
Camera DownscaledCamera(const Camera& full, int downscale);

struct ColourView {
  Camera camera;  // of `image` (DownscaledCamera of the view's camera)
  cv::Mat image;  // 8-bit BGR or Mono8, as cv::imdecode gives
};

// Decodes one view's JPEG against its full-size camera. InvalidArgument for a
// downscale below 1; DataLoss when the bytes do not decode or the image is not
// (W / s) × (H / s) 8-bit mono or colour (a wrong image would paint the mesh
// with another camera's pixels).
Result<ColourView> DecodeColourView(std::string_view jpeg, int downscale, const Camera& full);

}  // namespace hullcast::recon
