// Camera frames → the images the silhouette pipeline works on (RGB8 or Mono8),
// for every pixel format a backend delivers: Mono8, RGB8, BGR8, Bayer 8-bit
// (demosaiced, capture/demosaic.h), YUYV 4:2:2 and MJPEG (UVC cameras). Pure
// functions, tested without hardware.
#pragma once

#include <cstdint>
#include <string>

#include <opencv2/core.hpp>

#include "capture/camera_device.h"
#include "core/status.h"

namespace hullcast::capture {

// YUYV (YUY2) 4:2:2, BT.601 limited range (what UVC cameras send) → RGB8.
// `width` must be even; `stride` ≥ 2·width.
Status YuyvToRgb(const uint8_t* data, size_t size, int width, int height, size_t stride, cv::Mat* rgb);

// Converts `frame` into `image` (CV_8UC3 in R G B order, or CV_8UC1 for Mono8).
// InvalidArgument for an unknown pixel format, DataLoss when the buffer is smaller
// than the format needs or does not decode (corrupt MJPEG), never aborts.
Status FrameToImage(const CameraFrame& frame, cv::Mat* image);

// Bytes a frame of this format and size needs (0 for compressed formats and
// unknown names).
size_t FrameBytes(const std::string& pixel_format, int width, int height);

}  // namespace hullcast::capture
