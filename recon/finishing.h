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
#include "core/polygon.h"
#include "core/status.h"

namespace hullcast::recon {

// An Embree 3 scene of one triangle mesh for occlusion rays: visibility of
// vertices from cameras here, hull-silhouette queries in the tests.
// Thread-safe queries once created.
//
// Built for one frame and thrown away (a live hull changes every frame), so
// the build is the cheap one: every scene shares one process-wide Embree
// device (rtcNewDevice costs 0.2–1 ms of CPU and starts its own thread
// state; a worker would pay it 25 times a second) and the BVH is built at
// RTC_BUILD_QUALITY_LOW (a third of the build CPU of the default for the
// latency bench's ~4400-triangle hulls, 0.5 vs 1.5 ms; its ~7400 rays a
// frame get ~10 % slower, 0.15 ms). Rays are traced one at a time: packets
// of 16 (rtcOccluded16, one camera per packet) were 35 % slower here, the
// rays of neighbouring vertex ids are not coherent enough.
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
  double ms_scene = 0;    // of which normals + the Embree scene (BVH build)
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

// The camera of an image resampled by (sx, sy) with pixel footprints kept
// centred: u = (x + 0.5)·sx − 0.5 (likewise y), size (width, height).
// DownscaledCamera is this with sx = w/W, sy = h/H.
Camera ResampledCamera(const Camera& camera, double sx, double sy, int width, int height);

// A pixel rectangle [x0, x1) × [y0, y1) of an image; empty when x1 <= x0 or y1 <= y0.
struct PixelBox {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  bool empty() const { return x1 <= x0 || y1 <= y0; }
};

// The bounding box of a silhouette's outer rings grown by `margin` pixels,
// clipped to width × height: a visual hull projects into every silhouette it
// was carved from, so the colour pass needs no pixel outside it (the margin
// covers bilinear samples and the rim).
PixelBox SilhouetteBox(const Silhouette& silhouette, double margin, int width, int height);

struct ColourDecodeOptions {
  // Decode at 1/scale of the JPEG's size (1, 2, 4 or 8) with libjpeg's
  // scaled inverse DCT: the reduced image is computed from the DCT
  // coefficients directly (each output pixel the mean of its scale × scale
  // block, pixel footprints centred as ResampledCamera assumes), so
  // decoding costs about 1/scale² of the IDCT and colour conversion work.
  int scale = 1;
  // Decode only these pixels of the full-size camera's image (empty = all):
  // the rows above are skipped without the IDCT (jpeg_skip_scanlines), the
  // rows below not decoded at all, the columns cropped to the JPEG's iMCU
  // grid (jpeg_crop_scanline). The view's camera is shifted to the crop.
  PixelBox region;
  Status Validate() const;
};

struct ColourView {
  Camera camera;  // of `image`: the view's camera downscaled, scaled and cropped as decoded
  cv::Mat image;  // 8-bit BGR or Mono8
};

// Decodes one view's JPEG against its full-size camera (libjpeg-turbo).
// InvalidArgument for a downscale below 1 or bad decode options; DataLoss
// when the bytes do not decode or the image is not (W / s) × (H / s) 8-bit
// mono or colour (a wrong image would paint the mesh with another camera's
// pixels).
Result<ColourView> DecodeColourView(std::string_view jpeg, int downscale, const Camera& full,
                                    const ColourDecodeOptions& decode = {});

}  // namespace hullcast::recon
