// The camera interface of the capture daemon (issue 5): one object per physical
// camera, whatever the transport (GigE Vision / USB3 Vision through Aravis, UVC
// through V4L2). The daemon only sees this interface, so the synchronization and
// the silhouette pipeline are the same for every backend, and a backend's faults
// (a camera that vanishes, a corrupt buffer) come back as Status values.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "core/clock.h"
#include "core/status.h"

namespace hullcast::capture {

enum class TriggerMode {
  kSoftware,  // the daemon fires TriggerSoftware on every camera at the room rate
  kLine0,     // external sync generator on the camera's Line0 input
  kFreeRun,   // TriggerMode Off; frames matched across cameras by timestamp slots
};
const char* TriggerModeName(TriggerMode mode);
Result<TriggerMode> ParseTriggerMode(const std::string& name);  // software | line0 | free

// What the daemon asks of a camera; 0 / empty = leave the device's value.
struct CameraSettings {
  std::string pixel_format = "RGB8";  // GenICam name: Mono8, RGB8, BayerRG8..., YUYV, MJPEG (V4L2)
  int roi_x = 0, roi_y = 0;
  int width = 0, height = 0;  // 0 = the device's full sensor (or current size)
  int binning = 1;
  double exposure_us = 0;
  double gain_db = -1;         // < 0: leave
  double frame_rate = 25.0;    // free run only (and V4L2 frame interval)
  TriggerMode trigger = TriggerMode::kSoftware;
  int buffers = 8;             // buffer pool size
  // GigE Vision stream (Aravis ArvGvStream properties): resend lost packets, how
  // long to wait for a missing packet, how long to keep an incomplete frame.
  bool packet_resend = true;
  int packet_timeout_ms = 20;
  int frame_retention_ms = 200;
  int packet_size = 0;         // GevSCPSPacketSize, 0 = the device's
  bool enable_ptp = true;      // IEEE 1588 when the camera exposes it
  bool enable_chunks = false;  // chunk data (timestamps, exposure) when available

  Status Validate() const;
};

// One image as it came from the device, before any conversion.
struct CameraFrame {
  std::string pixel_format;   // GenICam / V4L2 name of `data`'s layout
  int width = 0, height = 0;
  size_t stride = 0;          // bytes per row of `data` (0 for compressed formats)
  std::vector<uint8_t> data;
  uint64_t device_frame_id = 0;      // GVSP block id / V4L2 sequence
  int64_t camera_timestamp_ns = 0;   // the camera's clock (PTP when enabled)
  int64_t host_wall_ns = 0;          // host clock when the frame reached the host (Aravis: its leader)
  int64_t host_monotonic_ns = 0;     // the same instant on the monotonic clock
  double exposure_us = 0;            // as configured (or from chunk data)
  double gain_db = 0;
  bool complete = true;              // false: missing packets, truncated
  // Finished frames the backend passed over in its receive queue to hand out
  // this newer one (a live room wants the newest view, not a backlog).
  uint64_t skipped_before = 0;
};

struct CameraStats {
  uint64_t completed = 0;   // complete buffers delivered
  uint64_t failures = 0;    // incomplete / corrupt buffers
  uint64_t underruns = 0;   // frames lost because no buffer was free
  uint64_t timeouts = 0;    // Grab deadlines missed
  uint64_t resent_packets = 0;
  uint64_t missing_packets = 0;
  uint64_t sequence_gaps = 0;  // V4L2: frames missing from `sequence`
  uint64_t triggers = 0;
};

// Discovery result (hullcast cameras).
struct CameraInfo {
  std::string backend;   // aravis | v4l2
  std::string id;        // Aravis device id / V4L2 device node
  std::string address;
  std::string serial;
  std::string vendor, model;
  std::string protocol;  // GigEVision, USB3Vision, V4L2 driver name
};

class CameraDevice {
 public:
  virtual ~CameraDevice() = default;
  virtual std::string Describe() const = 0;  // "aravis 127.0.0.2 (HC-SIM-00)"

  virtual Status Open() = 0;
  virtual Status Configure(const CameraSettings& settings) = 0;
  virtual Status Start() = 0;
  virtual Status Stop() = 0;
  virtual void Close() = 0;
  virtual bool is_open() const = 0;

  // Software trigger (TriggerSoftware). Thread-safe against Grab.
  virtual Status Trigger() = 0;
  // The next frame, complete or not (frame.complete), or DeadlineExceeded.
  virtual Result<CameraFrame> Grab(const Deadline& deadline) = 0;

  virtual CameraStats stats() const = 0;
  virtual std::string last_error() const = 0;
  // What the device does not support among the requested features (PTP, chunks,
  // binning...), for health and logs.
  virtual std::vector<std::string> notes() const { return {}; }
};

}  // namespace hullcast::capture
