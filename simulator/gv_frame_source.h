// Where the simulated GigE Vision cameras get their pictures: a frame source
// renders camera c's view of scene frame f. The studio's renderer is the real
// one (StudioFrameSource); PatternFrameSource is a test card that encodes the
// frame index and camera in its pixels, so serving and receiving can be tested
// without building the scene, and a received image can be decoded back to the
// scene frame it shows.
#pragma once

#include <cstdint>
#include <string>

#include <opencv2/core.hpp>

#include "core/status.h"

namespace hullcast::sim {

class Studio;

class GvFrameSource {
 public:
  virtual ~GvFrameSource() = default;
  virtual int num_cameras() const = 0;
  virtual std::string camera_id(int camera) const = 0;
  virtual cv::Size image_size(int camera) const = 0;
  virtual double TimeOfFrame(int64_t frame) const = 0;
  // Camera `camera`'s view of scene frame `frame` (any frame >= 0), CV_8UC3 in RGB
  // order, image_size(camera). Must be thread-safe: every camera renders on its
  // own thread.
  virtual Status RenderRgb(int64_t frame, int camera, cv::Mat* rgb) const = 0;
};

// The studio's Embree renderer (Studio::RenderView).
class StudioFrameSource final : public GvFrameSource {
 public:
  explicit StudioFrameSource(const Studio& studio) : studio_(studio) {}
  int num_cameras() const override;
  std::string camera_id(int camera) const override;
  cv::Size image_size(int camera) const override;
  double TimeOfFrame(int64_t frame) const override;
  Status RenderRgb(int64_t frame, int camera, cv::Mat* rgb) const override;

 private:
  const Studio& studio_;
};

// A test card: smooth colour ramps that move with the frame index, and a strip of
// 2×24 cells across the top that holds the frame index (low 24 bits) and the
// camera index (next 8 bits) in black/white cells of `cell` pixels, robust to
// Mono and Bayer conversion (DecodePatternFrame reads them back).
class PatternFrameSource final : public GvFrameSource {
 public:
  PatternFrameSource(int num_cameras, int width, int height, double frame_rate = 25.0)
      : num_cameras_(num_cameras), width_(width), height_(height), frame_rate_(frame_rate) {}
  int num_cameras() const override { return num_cameras_; }
  std::string camera_id(int camera) const override;
  cv::Size image_size(int) const override { return {width_, height_}; }
  double TimeOfFrame(int64_t frame) const override { return frame / frame_rate_; }
  Status RenderRgb(int64_t frame, int camera, cv::Mat* rgb) const override;

 private:
  int num_cameras_, width_, height_;
  double frame_rate_;
};

struct PatternCode {
  int64_t frame = 0;
  int camera = 0;
};
// Reads the code strip of a PatternFrameSource image (any of RGB, grey, or
// demosaiced Bayer); fails when the strip is not there (a foreign image).
Result<PatternCode> DecodePatternFrame(const cv::Mat& rgb_or_grey);

}  // namespace hullcast::sim
