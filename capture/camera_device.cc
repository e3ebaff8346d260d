#include "capture/camera_device.h"

namespace hullcast::capture {

const char* TriggerModeName(TriggerMode mode) {
  switch (mode) {
    case TriggerMode::kSoftware: return "software";
    case TriggerMode::kLine0: return "line0";
    case TriggerMode::kFreeRun: return "free";
  }
  return "?";
}

Result<TriggerMode> ParseTriggerMode(const std::string& name) {
  if (name == "software") return TriggerMode::kSoftware;
  if (name == "line0") return TriggerMode::kLine0;
  if (name == "free") return TriggerMode::kFreeRun;
  return InvalidArgumentError("trigger '" + name + "' is not one of software, line0, free");
}

Status CameraSettings::Validate() const {
  if (pixel_format.empty()) return InvalidArgumentError("camera.pixel_format is empty");
  if (roi_x < 0 || roi_y < 0 || width < 0 || height < 0) return InvalidArgumentError("camera region is negative");
  if ((width == 0) != (height == 0)) return InvalidArgumentError("camera width and height: both or neither");
  if (binning < 1 || binning > 16) return InvalidArgumentError("camera.binning must be in 1..16");
  if (!(frame_rate > 0 && frame_rate <= 1000)) return InvalidArgumentError("camera.frame_rate must be in (0, 1000]");
  if (buffers < 2 || buffers > 256) return InvalidArgumentError("camera.buffers must be in 2..256");
  if (packet_timeout_ms < 1 || frame_retention_ms < 1) return InvalidArgumentError("camera stream timeouts must be >= 1 ms");
  if (packet_size < 0 || (packet_size > 0 && packet_size < 576)) return InvalidArgumentError("camera.packet_size must be 0 or >= 576");
  return Status::Ok();
}

}  // namespace hullcast::capture
