#include "capture/demosaic.h"

#include <string>

#include <opencv2/imgproc.hpp>

namespace hullcast::capture {

Result<BayerPattern> BayerPatternFromPixelFormat(std::string_view f) {
  if (f == "BayerRG8") return BayerPattern::kRGGB;
  if (f == "BayerGR8") return BayerPattern::kGRBG;
  if (f == "BayerGB8") return BayerPattern::kGBRG;
  if (f == "BayerBG8") return BayerPattern::kBGGR;
  return InvalidArgumentError("not an 8-bit Bayer pixel format: '" + std::string(f) + "'");
}

namespace {
// OpenCV names a Bayer pattern by the 2nd and 3rd pixels of its 2nd row, so
// GenICam's RG (R G / G B) is OpenCV's BG, and so on.
int ConversionCode(BayerPattern p, DemosaicMethod m) {
  const bool ea = m == DemosaicMethod::kEdgeAware;
  switch (p) {
    case BayerPattern::kRGGB: return ea ? cv::COLOR_BayerBG2RGB_EA : cv::COLOR_BayerBG2RGB;
    case BayerPattern::kGRBG: return ea ? cv::COLOR_BayerGB2RGB_EA : cv::COLOR_BayerGB2RGB;
    case BayerPattern::kGBRG: return ea ? cv::COLOR_BayerGR2RGB_EA : cv::COLOR_BayerGR2RGB;
    case BayerPattern::kBGGR: return ea ? cv::COLOR_BayerRG2RGB_EA : cv::COLOR_BayerRG2RGB;
  }
  return cv::COLOR_BayerBG2RGB;
}
}  // namespace

Status Demosaic(const ImageView& raw, BayerPattern pattern, DemosaicMethod method, cv::Mat* rgb) {
  if (raw.empty()) return InvalidArgumentError("demosaic: empty image");
  if (raw.channels != 1)
    return InvalidArgumentError("demosaic: a Bayer mosaic has 1 channel, got " + std::to_string(raw.channels));
  if (raw.width < 2 || raw.height < 2) return InvalidArgumentError("demosaic: image smaller than 2x2");
  if (raw.stride < static_cast<size_t>(raw.width)) return InvalidArgumentError("demosaic: stride below the row size");
  const cv::Mat src(raw.height, raw.width, CV_8UC1, const_cast<uint8_t*>(raw.data), raw.stride);
  cv::cvtColor(src, *rgb, ConversionCode(pattern, method));
  return Status::Ok();
}

}  // namespace hullcast::capture
