// GigE Vision / USB3 Vision cameras through Aravis 0.8 (issue 5). Everything is
// set through GenICam features (PixelFormat, region, BinningHorizontal/Vertical,
// ExposureTime, Gain, AcquisitionFrameRate, TriggerSelector/Mode/Source), so any
// compliant camera — and the simulator's fake GV cameras — take the same path.
// Features a camera does not implement are noted (notes()) and skipped, not errors.
#pragma once

#include <atomic>
#include <mutex>
#include <string>
#include <vector>

#include "capture/camera_device.h"

// Aravis types, kept out of this header (glib pulls in a lot).
typedef struct _ArvCamera ArvCamera;
typedef struct _ArvStream ArvStream;

namespace hullcast::capture {

struct AravisTarget {
  std::string address;  // IP address of a GigE camera (or any Aravis device id)
  std::string serial;   // opened by serial number when set (looked up in the device list)
};

class AravisCamera final : public CameraDevice {
 public:
  explicit AravisCamera(AravisTarget target);
  ~AravisCamera() override;

  std::string Describe() const override;
  Status Open() override;
  Status Configure(const CameraSettings& settings) override;
  Status Start() override;
  Status Stop() override;
  void Close() override;
  bool is_open() const override { return camera_ != nullptr; }
  Status Trigger() override;
  Result<CameraFrame> Grab(const Deadline& deadline) override;
  CameraStats stats() const override;
  std::string last_error() const override;
  std::vector<std::string> notes() const override;

 private:
  Status Fail(Status s);  // records last_error
  void Note(const std::string& note);

  AravisTarget target_;
  CameraSettings settings_;
  // Guards camera_ against Trigger() from the trigger thread while the pipeline
  // thread reconfigures or closes; the stream queue itself is thread-safe.
  mutable std::mutex mu_;
  ArvCamera* camera_ = nullptr;
  ArvStream* stream_ = nullptr;
  bool acquiring_ = false;
  std::string device_id_;
  std::atomic<uint64_t> completed_{0}, failures_{0}, timeouts_{0}, triggers_{0};
  mutable std::mutex err_mu_;
  std::string last_error_;
  std::vector<std::string> notes_;
};

// Every Aravis device (GigE Vision, USB3 Vision, and Aravis' own fake interface
// when enabled) after a fresh discovery.
std::vector<CameraInfo> ListAravisCameras();

}  // namespace hullcast::capture
