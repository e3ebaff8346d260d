// UVC cameras through V4L2 (issue 5): discovery of /dev/video* capture devices,
// format negotiation (YUYV preferred — uncompressed, no decode cost — then
// MJPEG, decoded with OpenCV), mmap streaming, monotonic timestamps, and drops
// detected from gaps in the driver's `sequence` counter. The pure parts
// (timestamps, gap counting, format choice) are free functions with unit tests;
// YUYV conversion is in capture/frame_convert.h. UVC has no software trigger:
// Trigger() is a no-op and such cameras run free, matched by timestamp slots.
#pragma once

#include <sys/time.h>

#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "capture/camera_device.h"

namespace hullcast::capture {

// struct timeval of a V4L2 buffer (CLOCK_MONOTONIC when the driver sets
// V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC) → nanoseconds.
int64_t TimevalToNanos(const timeval& tv);
// A monotonic timestamp → the wall clock, given one simultaneous reading of both.
int64_t MonotonicToWall(int64_t monotonic_ns, int64_t mono_now_ns, int64_t wall_now_ns);

// Frames missing between consecutive `sequence` numbers (32-bit, wrapping).
class SequenceGapCounter {
 public:
  // Returns the frames missing before `sequence` (0 for the first frame and in order).
  uint64_t Next(uint32_t sequence);
  uint64_t gaps() const { return gaps_; }
  void Reset() { last_.reset(); }

 private:
  std::optional<uint32_t> last_;
  uint64_t gaps_ = 0;
};

// FourCC helpers: V4L2_PIX_FMT_YUYV → "YUYV".
std::string FourccName(uint32_t fourcc);
// The format to ask for among those a device offers: the requested one when
// offered ("YUYV"/"MJPEG"/...), else YUYV, else MJPEG; nullopt when none fits.
std::optional<uint32_t> ChooseFormat(const std::vector<uint32_t>& offered, const std::string& requested);

class V4l2Camera final : public CameraDevice {
 public:
  explicit V4l2Camera(std::string device);  // "/dev/video0"
  ~V4l2Camera() override;

  std::string Describe() const override { return "v4l2 " + device_; }
  Status Open() override;
  Status Configure(const CameraSettings& settings) override;
  Status Start() override;
  Status Stop() override;
  void Close() override;
  bool is_open() const override { return fd_ >= 0; }
  Status Trigger() override { return Status::Ok(); }
  Result<CameraFrame> Grab(const Deadline& deadline) override;
  CameraStats stats() const override;
  std::string last_error() const override;

 private:
  Status Fail(Status s);
  void Unmap();

  std::string device_;
  int fd_ = -1;
  uint32_t fourcc_ = 0;
  int width_ = 0, height_ = 0;
  size_t stride_ = 0;
  struct Mapped {
    void* data = nullptr;
    size_t length = 0;
  };
  std::vector<Mapped> buffers_;
  bool streaming_ = false;
  SequenceGapCounter gaps_;
  CameraStats stats_;
  mutable std::mutex mu_;
  std::string last_error_;
};

// Every /dev/video* node that is a video capture device.
std::vector<CameraInfo> ListV4l2Cameras();

}  // namespace hullcast::capture
