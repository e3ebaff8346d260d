#include "capture/frame_convert.h"

#include <algorithm>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "capture/demosaic.h"

namespace hullcast::capture {
namespace {

inline uint8_t Clamp8(int v) { return static_cast<uint8_t>(std::clamp(v, 0, 255)); }

}  // namespace

size_t FrameBytes(const std::string& f, int width, int height) {
  if (width <= 0 || height <= 0) return 0;
  const size_t n = static_cast<size_t>(width) * static_cast<size_t>(height);
  if (f == "Mono8" || f.rfind("Bayer", 0) == 0) return n;
  if (f == "RGB8" || f == "BGR8" || f == "RGB8Packed" || f == "BGR8Packed") return 3 * n;
  if (f == "YUYV" || f == "YUV422_8" || f == "YUV422_YUYV_Packed") return 2 * n;
  return 0;
}

Status YuyvToRgb(const uint8_t* data, size_t size, int width, int height, size_t stride, cv::Mat* rgb) {
  if (width <= 0 || height <= 0 || (width & 1) != 0) {
    return InvalidArgumentError("YUYV: bad size " + std::to_string(width) + "x" + std::to_string(height));
  }
  if (stride < static_cast<size_t>(2 * width)) return InvalidArgumentError("YUYV: stride below 2*width");
  if (data == nullptr || size < stride * static_cast<size_t>(height - 1) + 2 * static_cast<size_t>(width)) {
    return DataLossError("YUYV: buffer of " + std::to_string(size) + " bytes too small for " +
                         std::to_string(width) + "x" + std::to_string(height));
  }
  rgb->create(height, width, CV_8UC3);
  // BT.601 limited range in 8.8 fixed point: R = 1.164(Y−16) + 1.596(V−128), …
  for (int y = 0; y < height; ++y) {
    const uint8_t* s = data + stride * y;
    uint8_t* d = rgb->ptr<uint8_t>(y);
    for (int x = 0; x < width; x += 2, s += 4, d += 6) {
      const int u = s[1] - 128, v = s[3] - 128;
      const int ruv = 409 * v, guv = -100 * u - 208 * v, buv = 516 * u;
      for (int k = 0; k < 2; ++k) {
        const int c = 298 * (s[2 * k] - 16) + 128;
        d[3 * k + 0] = Clamp8((c + ruv) >> 8);
        d[3 * k + 1] = Clamp8((c + guv) >> 8);
        d[3 * k + 2] = Clamp8((c + buv) >> 8);
      }
    }
  }
  return Status::Ok();
}

Status FrameToImage(const CameraFrame& frame, cv::Mat* image) {
  const std::string& f = frame.pixel_format;
  if (f == "MJPEG" || f == "MJPG" || f == "JPEG") {
    if (frame.data.empty()) return DataLossError("MJPEG: empty buffer");
    cv::Mat bgr = cv::imdecode(cv::Mat(1, static_cast<int>(frame.data.size()), CV_8UC1,
                                       const_cast<uint8_t*>(frame.data.data())),
                               cv::IMREAD_COLOR);
    if (bgr.empty()) return DataLossError("MJPEG: buffer does not decode");
    if ((frame.width > 0 && bgr.cols != frame.width) || (frame.height > 0 && bgr.rows != frame.height)) {
      return DataLossError("MJPEG: decoded size differs from the negotiated one");
    }
    cv::cvtColor(bgr, *image, cv::COLOR_BGR2RGB);
    return Status::Ok();
  }
  const size_t need = FrameBytes(f, frame.width, frame.height);
  if (need == 0) {
    if (frame.width <= 0 || frame.height <= 0) {
      return InvalidArgumentError("zero-size image " + std::to_string(frame.width) + "x" +
                                  std::to_string(frame.height));
    }
    return InvalidArgumentError("unsupported pixel format '" + f + "'");
  }
  const size_t row = need / static_cast<size_t>(frame.height);
  const size_t stride = frame.stride != 0 ? frame.stride : row;
  if (stride < row || frame.data.size() < stride * (frame.height - 1) + row) {
    return DataLossError("buffer of " + std::to_string(frame.data.size()) + " bytes too small for " + f + " " +
                         std::to_string(frame.width) + "x" + std::to_string(frame.height));
  }
  auto* p = const_cast<uint8_t*>(frame.data.data());
  if (f == "Mono8") {
    cv::Mat(frame.height, frame.width, CV_8UC1, p, stride).copyTo(*image);
    return Status::Ok();
  }
  if (f == "RGB8" || f == "RGB8Packed") {
    cv::Mat(frame.height, frame.width, CV_8UC3, p, stride).copyTo(*image);
    return Status::Ok();
  }
  if (f == "BGR8" || f == "BGR8Packed") {
    cv::cvtColor(cv::Mat(frame.height, frame.width, CV_8UC3, p, stride), *image, cv::COLOR_BGR2RGB);
    return Status::Ok();
  }
  if (f.rfind("Bayer", 0) == 0) {
    HC_ASSIGN_OR_RETURN(BayerPattern pattern, BayerPatternFromPixelFormat(f));
    ImageView raw{frame.data.data(), frame.width, frame.height, 1, stride};
    return Demosaic(raw, pattern, DemosaicMethod::kBilinear, image);
  }
  return YuyvToRgb(frame.data.data(), frame.data.size(), frame.width, frame.height, stride, image);
}

}  // namespace hullcast::capture
