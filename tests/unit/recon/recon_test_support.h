// Shared by the recon tests and the EPVH benchmark: the dino-sparse loader, an
// independent silhouette rasteriser and scores against masks. Test-only code.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "core/camera.h"
#include "core/mesh.h"
#include "core/status.h"
#include "proto/hullcast.pb.h"

namespace hullcast::recon::testing {

struct MaskedView {
  Camera camera;
  cv::Mat mask;  // CV_8U, 255 foreground
};

// The 16 dino-sparse views (3×4 projection text + masks), sorted by name.
// `root` is the project root (HULLCAST_SOURCE_DIR).
Result<std::vector<MaskedView>> LoadDinoSparse(const std::string& root);

// Pixels whose centre lies inside a projected triangle of `mesh` (pixel-centre
// sampling with exact edge tests; each triangle projected with the full camera
// model, distortion included). A mesh vertex behind the camera drops its triangles.
cv::Mat RasterizeMesh(const TriangleMesh& mesh, const Camera& camera);

struct MaskScore {
  double iou = 0;
  double precision = 0;  // rasterised pixels inside the mask / rasterised pixels
  double recall = 0;     // mask pixels covered / mask pixels
};
MaskScore ScoreAgainstMask(const cv::Mat& raster, const cv::Mat& mask);

// What a capture daemon publishes for one view: the contours of `mask`
// (default ContourOptions) in a SilhouetteFrame with the camera's id, index
// and image size; frame id and times are left to the caller.
Result<v1::SilhouetteFrame> SilhouetteFrameOf(const std::string& camera_id, uint32_t camera_index,
                                              const Camera& camera, const cv::Mat& mask);

}  // namespace hullcast::recon::testing
