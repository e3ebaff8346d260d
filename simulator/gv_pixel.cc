#include "simulator/gv_pixel.h"

#include <cstring>

#include <opencv2/imgproc.hpp>

namespace hullcast::sim {
namespace {

struct FormatInfo {
  GvPixelFormat format;
  const char* name;
  int bytes;
};

constexpr FormatInfo kFormats[] = {
    {GvPixelFormat::kMono8, "Mono8", 1},       {GvPixelFormat::kMono16, "Mono16", 2},
    {GvPixelFormat::kBayerGR8, "BayerGR8", 1}, {GvPixelFormat::kBayerRG8, "BayerRG8", 1},
    {GvPixelFormat::kBayerGB8, "BayerGB8", 1}, {GvPixelFormat::kBayerBG8, "BayerBG8", 1},
    {GvPixelFormat::kRGB8, "RGB8", 3},
};

const FormatInfo* Find(GvPixelFormat f) {
  for (const auto& i : kFormats) {
    if (i.format == f) return &i;
  }
  return nullptr;
}

// Channel (0 = R, 1 = G, 2 = B) seen by photosite (x, y) of a Bayer pattern. The
// name lists the top-left 2×2 cell row by row: BayerRG8 = R G / G B.
inline int BayerChannel(GvPixelFormat f, int x, int y) {
  const int cell = ((y & 1) << 1) | (x & 1);  // 0 TL, 1 TR, 2 BL, 3 BR
  switch (f) {
    case GvPixelFormat::kBayerRG8: { static constexpr int c[4] = {0, 1, 1, 2}; return c[cell]; }
    case GvPixelFormat::kBayerBG8: { static constexpr int c[4] = {2, 1, 1, 0}; return c[cell]; }
    case GvPixelFormat::kBayerGR8: { static constexpr int c[4] = {1, 0, 2, 1}; return c[cell]; }
    case GvPixelFormat::kBayerGB8: { static constexpr int c[4] = {1, 2, 0, 1}; return c[cell]; }
    default: return 1;
  }
}

}  // namespace

Result<GvPixelFormat> ParseGvPixelFormat(const std::string& name) {
  for (const auto& i : kFormats) {
    if (name == i.name) return i.format;
  }
  std::string all;
  for (const auto& i : kFormats) all += std::string(all.empty() ? "" : ", ") + i.name;
  return InvalidArgumentError("pixel format '" + name + "' is not one of " + all);
}

const char* GvPixelFormatName(GvPixelFormat format) {
  const FormatInfo* i = Find(format);
  return i != nullptr ? i->name : "unknown";
}

const std::vector<std::string>& GvPixelFormatNames() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (const auto& i : kFormats) n.push_back(i.name);
    return n;
  }();
  return names;
}

int GvBytesPerPixel(GvPixelFormat format) {
  const FormatInfo* i = Find(format);
  return i != nullptr ? i->bytes : 0;
}

bool IsGvPixelFormat(uint32_t code) { return Find(static_cast<GvPixelFormat>(code)) != nullptr; }

Status ConvertRgbToGv(const cv::Mat& rgb, GvPixelFormat format, int x, int y, int width, int height,
                      uint8_t* out, size_t out_size) {
  if (rgb.empty() || rgb.type() != CV_8UC3) return InvalidArgumentError("ConvertRgbToGv: expected a CV_8UC3 image");
  if (width <= 0 || height <= 0) return InvalidArgumentError("ConvertRgbToGv: empty region");
  const int bpp = GvBytesPerPixel(format);
  if (bpp == 0) return InvalidArgumentError("ConvertRgbToGv: unsupported pixel format");
  const size_t need = static_cast<size_t>(width) * height * bpp;
  if (out == nullptr || out_size < need) {
    return InvalidArgumentError("ConvertRgbToGv: buffer of " + std::to_string(out_size) + " bytes, " +
                                std::to_string(need) + " needed");
  }
  cv::Mat window;
  if (x >= 0 && y >= 0 && x + width <= rgb.cols && y + height <= rgb.rows) {
    window = rgb(cv::Rect(x, y, width, height));
  } else {
    cv::resize(rgb, window, cv::Size(width, height), 0, 0, cv::INTER_AREA);
  }
  switch (format) {
    case GvPixelFormat::kRGB8: {
      for (int r = 0; r < height; ++r) std::memcpy(out + static_cast<size_t>(r) * width * 3, window.ptr(r), width * 3);
      return Status::Ok();
    }
    case GvPixelFormat::kMono8: {
      cv::Mat dst(height, width, CV_8UC1, out);
      cv::cvtColor(window, dst, cv::COLOR_RGB2GRAY);
      return Status::Ok();
    }
    case GvPixelFormat::kMono16: {
      cv::Mat grey;
      cv::cvtColor(window, grey, cv::COLOR_RGB2GRAY);
      cv::Mat dst(height, width, CV_16UC1, out);
      grey.convertTo(dst, CV_16U, 257.0);  // full 16-bit range, little endian like the fake camera's Mono16
      return Status::Ok();
    }
    default: {  // Bayer 8
      for (int r = 0; r < height; ++r) {
        const uint8_t* src = window.ptr<uint8_t>(r);
        uint8_t* dst = out + static_cast<size_t>(r) * width;
        const int c0 = BayerChannel(format, 0, r), c1 = BayerChannel(format, 1, r);
        for (int c = 0; c + 1 < width; c += 2) {
          dst[c] = src[3 * c + c0];
          dst[c + 1] = src[3 * (c + 1) + c1];
        }
        if (width & 1) dst[width - 1] = src[3 * (width - 1) + c0];
      }
      return Status::Ok();
    }
  }
}

Result<cv::Mat> GvToRgb(const uint8_t* data, size_t size, GvPixelFormat format, int width, int height) {
  const int bpp = GvBytesPerPixel(format);
  if (bpp == 0) return InvalidArgumentError("GvToRgb: unsupported pixel format");
  const size_t need = static_cast<size_t>(width) * height * bpp;
  if (data == nullptr || size < need) {
    return DataLossError("GvToRgb: " + std::to_string(size) + " bytes, " + std::to_string(need) + " needed");
  }
  cv::Mat rgb;
  // The Mats below only read `data`; const_cast because cv::Mat has no const view.
  uint8_t* d = const_cast<uint8_t*>(data);
  switch (format) {
    case GvPixelFormat::kRGB8: cv::Mat(height, width, CV_8UC3, d).copyTo(rgb); break;
    case GvPixelFormat::kMono8: cv::cvtColor(cv::Mat(height, width, CV_8UC1, d), rgb, cv::COLOR_GRAY2RGB); break;
    case GvPixelFormat::kMono16: {
      cv::Mat grey;
      cv::Mat(height, width, CV_16UC1, d).convertTo(grey, CV_8U, 1.0 / 257.0);
      cv::cvtColor(grey, rgb, cv::COLOR_GRAY2RGB);
      break;
    }
    default: {
      // OpenCV names Bayer codes by the second row's first two pixels (its docs'
      // "BG" pattern is PFNC's RG8), so map PFNC → OpenCV explicitly.
      int code = cv::COLOR_BayerBG2RGB;
      switch (format) {
        case GvPixelFormat::kBayerRG8: code = cv::COLOR_BayerBG2RGB; break;
        case GvPixelFormat::kBayerBG8: code = cv::COLOR_BayerRG2RGB; break;
        case GvPixelFormat::kBayerGR8: code = cv::COLOR_BayerGB2RGB; break;
        case GvPixelFormat::kBayerGB8: code = cv::COLOR_BayerGR2RGB; break;
        default: break;
      }
      cv::cvtColor(cv::Mat(height, width, CV_8UC1, d), rgb, code);
      break;
    }
  }
  return rgb;
}

}  // namespace hullcast::sim
