#include "capture/jpeg.h"

#include <string>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace hullcast::capture {

Status JpegOptions::Validate() const {
  if (quality < 1 || quality > 100) return InvalidArgumentError("jpeg options: quality must be in [1, 100]");
  if (downscale < 1 || downscale > 64) return InvalidArgumentError("jpeg options: downscale must be in [1, 64]");
  return Status::Ok();
}

Status EncodeJpeg(const ImageView& image, const JpegOptions& options, JpegImage* out) {
  HC_RETURN_IF_ERROR(options.Validate());
  if (image.empty()) return InvalidArgumentError("jpeg: empty image");
  if (image.channels != 1 && image.channels != 3)
    return InvalidArgumentError("jpeg: " + std::to_string(image.channels) + " channels (RGB8 or Mono8 expected)");
  if (image.stride < static_cast<size_t>(image.width) * image.channels)
    return InvalidArgumentError("jpeg: stride below the row size");
  if (image.width < options.downscale || image.height < options.downscale)
    return InvalidArgumentError("jpeg: image smaller than the downscale factor");
  const cv::Mat src(image.height, image.width, image.channels == 3 ? CV_8UC3 : CV_8UC1,
                    const_cast<uint8_t*>(image.data), image.stride);
  cv::Mat scaled = src;
  if (options.downscale > 1) {
    cv::resize(src, scaled, cv::Size(image.width / options.downscale, image.height / options.downscale), 0, 0,
               cv::INTER_AREA);
  }
  // OpenCV encodes BGR. A fresh Mat, so the conversion never writes into the caller's buffer.
  cv::Mat bgr;
  if (image.channels == 3) cv::cvtColor(scaled, bgr, cv::COLOR_RGB2BGR); else bgr = scaled;
  if (!cv::imencode(".jpg", bgr, out->bytes, {cv::IMWRITE_JPEG_QUALITY, options.quality}))
    return InternalError("jpeg: OpenCV could not encode the image");
  out->width = bgr.cols;
  out->height = bgr.rows;
  return Status::Ok();
}

}  // namespace hullcast::capture
