// Bayer mosaic → RGB8 for cameras that deliver raw sensor data (GenICam pixel
// formats BayerRG8, BayerGR8, BayerGB8, BayerBG8), through OpenCV's demosaicing.
#pragma once

#include <string_view>

#include <opencv2/core.hpp>

#include "core/image.h"
#include "core/status.h"

namespace hullcast::capture {

// Named after the colours of the top-left 2×2 block, row by row, as in GenICam's
// pixel format names (BayerRG8: R G on row 0, G B on row 1).
enum class BayerPattern { kRGGB, kGRBG, kGBRG, kBGGR };

// "BayerRG8" → kRGGB, etc. Other names → InvalidArgument.
Result<BayerPattern> BayerPatternFromPixelFormat(std::string_view pixel_format);

enum class DemosaicMethod {
  kBilinear,    // fastest
  kEdgeAware,   // OpenCV's edge-aware variant: fewer zipper artefacts on silhouette edges
};

// Demosaics an 8-bit mosaic (1 channel) into `rgb` (CV_8UC3, R G B order).
Status Demosaic(const ImageView& raw, BayerPattern pattern, DemosaicMethod method, cv::Mat* rgb);

}  // namespace hullcast::capture
