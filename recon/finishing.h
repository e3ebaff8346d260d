// Mesh finishing (thesis §1.2.2; METHODS.md "Mesh finishing"): per-vertex
// colour as the median over the cameras that see the vertex, visibility by
// ray casting against the mesh itself with Embree 3.
#pragma once

#include <vector>

#include <opencv2/core.hpp>

#include "core/camera.h"
#include "core/mesh.h"
#include "core/status.h"

namespace hullcast::recon {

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

}  // namespace hullcast::recon
