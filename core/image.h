// Non-owning view of an 8-bit image with interleaved channels (Mono8 = 1, RGB8 = 3).
// Stages take views so a camera buffer can be processed without a copy; owning
// images are cv::Mat at the edges.
#pragma once

#include <cstddef>
#include <cstdint>

namespace hullcast {

struct ImageView {
  const uint8_t* data = nullptr;
  int width = 0;
  int height = 0;
  int channels = 1;
  size_t stride = 0;  // bytes per row

  const uint8_t* row(int y) const { return data + static_cast<size_t>(y) * stride; }
  bool empty() const { return data == nullptr || width <= 0 || height <= 0; }
};

struct MutableImageView {
  uint8_t* data = nullptr;
  int width = 0;
  int height = 0;
  int channels = 1;
  size_t stride = 0;

  uint8_t* row(int y) const { return data + static_cast<size_t>(y) * stride; }
  operator ImageView() const { return {data, width, height, channels, stride}; }
};

}  // namespace hullcast
