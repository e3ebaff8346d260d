// JPEG of a camera's colour image for texturing (issue 5: quality and downscale
// configurable), through OpenCV's libjpeg encoder.
#pragma once

#include <cstdint>
#include <vector>

#include "core/image.h"
#include "core/status.h"

namespace hullcast::capture {

struct JpegOptions {
  int quality = 85;   // 1..100, libjpeg's quality scale
  int downscale = 1;  // integer factor ≥ 1; area averaging (no aliasing on fine texture)
  Status Validate() const;
};

struct JpegImage {
  std::vector<uint8_t> bytes;
  int width = 0;   // of the encoded image (after downscale)
  int height = 0;
};

// RGB8 or Mono8 view → JPEG bytes. `out` keeps its capacity between frames.
Status EncodeJpeg(const ImageView& image, const JpegOptions& options, JpegImage* out);

}  // namespace hullcast::capture
