// Pixel formats the simulated GigE Vision cameras deliver (the ones Aravis' fake
// camera GenICam description offers), and the conversion of a rendered RGB view
// into a camera's output buffer: region of interest, binning-free resize when the
// requested size differs from the render, and the colour filter array mosaic a
// single-chip Bayer sensor would record.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "core/status.h"

namespace hullcast::sim {

// PFNC codes (GigE Vision pixel format naming convention), the same values as
// Aravis' ARV_PIXEL_FORMAT_* so this header needs no Aravis include.
enum class GvPixelFormat : uint32_t {
  kMono8 = 0x01080001u,
  kMono16 = 0x01100007u,
  kBayerGR8 = 0x01080008u,
  kBayerRG8 = 0x01080009u,
  kBayerGB8 = 0x0108000au,
  kBayerBG8 = 0x0108000bu,
  kRGB8 = 0x02180014u,
};

// GenICam names: "Mono8", "Mono16", "BayerGR8", "BayerRG8", "BayerGB8", "BayerBG8", "RGB8".
Result<GvPixelFormat> ParseGvPixelFormat(const std::string& name);
const char* GvPixelFormatName(GvPixelFormat format);
const std::vector<std::string>& GvPixelFormatNames();
// Bytes per pixel of the packed format (1, 2 or 3).
int GvBytesPerPixel(GvPixelFormat format);
bool IsGvPixelFormat(uint32_t code);

// Writes the `width`×`height` window at (`x`, `y`) of `rgb` (CV_8UC3, RGB order)
// into `out` (`out_size` bytes, row-major, no padding) in `format`. When the window
// does not fit inside `rgb` (a region the sensor registers allow but the render is
// smaller), the whole render is resized to width×height instead: the camera then
// still shows the complete scene. Mono = ITU-R BT.601 luma (what OpenCV's
// RGB2GRAY computes), Mono16 = luma × 257, Bayer = the colour the filter above each
// photosite passes (no interpolation, exactly what a raw sensor reports).
Status ConvertRgbToGv(const cv::Mat& rgb, GvPixelFormat format, int x, int y, int width, int height,
                      uint8_t* out, size_t out_size);

// The inverse for tests and the in-process path: decodes a received buffer into
// RGB (Bayer by OpenCV's demosaicing, Mono replicated to three channels).
Result<cv::Mat> GvToRgb(const uint8_t* data, size_t size, GvPixelFormat format, int width, int height);

}  // namespace hullcast::sim
