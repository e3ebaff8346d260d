#include "simulator/gv_frame_source.h"

#include <cmath>
#include <cstdio>

#include <opencv2/imgproc.hpp>


namespace hullcast::sim {
namespace {

constexpr int kCodeBits = 32;  // 24 bits of frame index, 8 bits of camera index
// The strip: one row of kCodeBits data cells, framed by a white cell at the left
// and a black cell at the right so a decoder can tell a code from a random image.
int CellSize(int width) { return std::max(2, width / (kCodeBits + 2)); }

}  // namespace

std::string PatternFrameSource::camera_id(int camera) const {
  char buf[16];
  std::snprintf(buf, sizeof(buf), "cam%02d", camera);
  return buf;
}

Status PatternFrameSource::RenderRgb(int64_t frame, int camera, cv::Mat* rgb) const {
  if (camera < 0 || camera >= num_cameras_) return InvalidArgumentError("PatternFrameSource: no camera " + std::to_string(camera));
  if (frame < 0) return InvalidArgumentError("PatternFrameSource: negative frame");
  cv::Mat img(height_, width_, CV_8UC3);
  const int shift = static_cast<int>(frame % 256);
  for (int y = 0; y < height_; ++y) {
    auto* row = img.ptr<cv::Vec3b>(y);
    for (int x = 0; x < width_; ++x) {
      row[x] = cv::Vec3b(static_cast<uint8_t>((x + shift) & 0xff), static_cast<uint8_t>((y * 2 + camera * 31) & 0xff),
                         static_cast<uint8_t>((x + y + 3 * shift) & 0xff));
    }
  }
  const int cell = CellSize(width_);
  const uint32_t code = (static_cast<uint32_t>(frame) & 0xffffffu) | (static_cast<uint32_t>(camera & 0xff) << 24);
  auto fill = [&](int i, bool white) {
    cv::rectangle(img, cv::Rect(i * cell, 0, cell, 2 * cell), white ? cv::Scalar(255, 255, 255) : cv::Scalar(0, 0, 0),
                  cv::FILLED);
  };
  fill(0, true);
  for (int b = 0; b < kCodeBits; ++b) fill(1 + b, (code >> b) & 1u);
  fill(kCodeBits + 1, false);
  *rgb = img;
  return Status::Ok();
}

Result<PatternCode> DecodePatternFrame(const cv::Mat& image) {
  if (image.empty()) return InvalidArgumentError("DecodePatternFrame: empty image");
  cv::Mat grey;
  if (image.channels() == 3) cv::cvtColor(image, grey, cv::COLOR_RGB2GRAY);
  else grey = image;
  if (grey.depth() != CV_8U) return InvalidArgumentError("DecodePatternFrame: expected 8-bit pixels");
  const int cell = CellSize(grey.cols);
  if (grey.rows < 2 * cell || grey.cols < (kCodeBits + 2) * cell) {
    return InvalidArgumentError("DecodePatternFrame: image too small for the code strip");
  }
  // Mean over the inner part of each cell (a margin of a quarter cell keeps
  // demosaicing bleed at the edges out of it).
  auto level = [&](int i) {
    const int m = std::max(1, cell / 4);
    return cv::mean(grey(cv::Rect(i * cell + m, m, cell - 2 * m, 2 * cell - 2 * m)))[0];
  };
  if (level(0) < 200 || level(kCodeBits + 1) > 55) return NotFoundError("DecodePatternFrame: no code strip");
  uint32_t code = 0;
  for (int b = 0; b < kCodeBits; ++b) {
    const double v = level(1 + b);
    if (v > 55 && v < 200) return DataLossError("DecodePatternFrame: ambiguous cell " + std::to_string(b));
    if (v >= 200) code |= 1u << b;
  }
  return PatternCode{static_cast<int64_t>(code & 0xffffffu), static_cast<int>(code >> 24)};
}

}  // namespace hullcast::sim
