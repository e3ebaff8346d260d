// A minimal GigE Vision receiver for the simulator's tests: opens a camera by
// address through Aravis (the same calls a capture backend makes), configures
// trigger and pixel format, fires software triggers and pops complete buffers
// with deadlines. Header-only: tests/unit/simulator and tests/integration/sim_gv
// both use it.
#pragma once

#include <algorithm>

#include <arv.h>

#include <cstdint>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "core/clock.h"
#include "core/status.h"
#include "simulator/gv_server.h"

namespace hullcast::sim::testing {

// The addresses must be on an interface; try deploy/loopback-aliases (root) once.
inline Status EnsureLoopbackAliases(const std::vector<std::string>& addresses) {
  if (CheckInterfaceAddresses(addresses).ok()) return Status::Ok();
  const std::string cmd = std::string(HULLCAST_SOURCE_DIR) + "/deploy/loopback-aliases >/dev/null 2>&1";
  (void)std::system(cmd.c_str());
  return CheckInterfaceAddresses(addresses);
}

inline std::string GErrorText(GError* e) { return e != nullptr ? e->message : "unknown error"; }

struct Received {
  ArvBufferStatus status = ARV_BUFFER_STATUS_UNKNOWN;
  uint64_t frame_id = 0;
  uint64_t timestamp_ns = 0;
  uint32_t pixel_format = 0;
  int width = 0, height = 0;
  std::vector<uint8_t> data;
};

class GvClient {
 public:
  struct Config {
    std::string pixel_format = "RGB8";
    int width = 0, height = 0;            // 0 = leave the device's
    std::string trigger = "Software";     // "Software", "Line0" or "Off" (free run)
    int buffers = 8;
  };

  static Result<std::unique_ptr<GvClient>> Open(const std::string& address, const Config& config) {
    GError* err = nullptr;
    ArvCamera* cam = arv_camera_new(address.c_str(), &err);
    if (cam == nullptr) {
      Status s = UnavailableError("arv_camera_new(" + address + "): " + GErrorText(err));
      g_clear_error(&err);
      return s;
    }
    std::unique_ptr<GvClient> c(new GvClient(cam));
    HC_RETURN_IF_ERROR(c->Configure(config));
    return c;
  }

  ~GvClient() { Close(); }

  void Close() {
    if (stream_ != nullptr) {
      arv_camera_stop_acquisition(cam_, nullptr);
      g_clear_object(&stream_);
    }
    g_clear_object(&cam_);
  }

  ArvCamera* camera() { return cam_; }

  std::string Serial() {
    const char* s = arv_camera_get_device_serial_number(cam_, nullptr);
    return s != nullptr ? s : "";
  }

  Status Trigger() {
    GError* err = nullptr;
    arv_camera_software_trigger(cam_, &err);
    if (err != nullptr) {
      Status s = UnavailableError(std::string("software trigger: ") + err->message);
      g_clear_error(&err);
      return s;
    }
    return Status::Ok();
  }

  // The next buffer, complete or not, within `timeout_ms`; DeadlineExceeded when none.
  Result<Received> Pop(int timeout_ms) {
    ArvBuffer* b = arv_stream_timeout_pop_buffer(stream_, static_cast<guint64>(timeout_ms) * 1000);
    if (b == nullptr) return DeadlineExceededError("no buffer within " + std::to_string(timeout_ms) + " ms");
    Received r;
    r.status = arv_buffer_get_status(b);
    r.frame_id = arv_buffer_get_frame_id(b);
    r.timestamp_ns = arv_buffer_get_timestamp(b);
    if (r.status == ARV_BUFFER_STATUS_SUCCESS) {
      r.pixel_format = arv_buffer_get_image_pixel_format(b);
      r.width = arv_buffer_get_image_width(b);
      r.height = arv_buffer_get_image_height(b);
      size_t size = 0;
      const auto* d = static_cast<const uint8_t*>(arv_buffer_get_data(b, &size));
      r.data.assign(d, d + size);
    }
    arv_stream_push_buffer(stream_, b);
    return r;
  }

  // Triggers and waits for the complete frame of that trigger; retries the
  // trigger when the device did not answer (a trigger can be lost with a frame).
  Result<Received> TriggerAndPop(int timeout_ms) {
    HC_RETURN_IF_ERROR(Trigger());
    return Pop(timeout_ms);
  }

 private:
  explicit GvClient(ArvCamera* cam) : cam_(cam) {}

  Status Configure(const Config& config) {
    GError* err = nullptr;
    auto check = [&](const std::string& what) -> Status {
      if (err == nullptr) return Status::Ok();
      Status s = InternalError(what + ": " + err->message);
      g_clear_error(&err);
      return s;
    };
    if (config.width > 0 && config.height > 0) {
      arv_camera_set_region(cam_, 0, 0, config.width, config.height, &err);
      HC_RETURN_IF_ERROR(check("region"));
    }
    arv_camera_set_pixel_format_from_string(cam_, config.pixel_format.c_str(), &err);
    HC_RETURN_IF_ERROR(check("pixel format " + config.pixel_format));
    arv_camera_set_acquisition_mode(cam_, ARV_ACQUISITION_MODE_CONTINUOUS, &err);
    HC_RETURN_IF_ERROR(check("acquisition mode"));
    if (config.trigger == "Off") {
      arv_camera_set_string(cam_, "TriggerMode", "Off", &err);
      HC_RETURN_IF_ERROR(check("TriggerMode Off"));
    } else {
      arv_camera_set_string(cam_, "TriggerSelector", "FrameStart", &err);
      HC_RETURN_IF_ERROR(check("TriggerSelector"));
      arv_camera_set_string(cam_, "TriggerMode", "On", &err);
      HC_RETURN_IF_ERROR(check("TriggerMode On"));
      arv_camera_set_string(cam_, "TriggerSource", config.trigger.c_str(), &err);
      HC_RETURN_IF_ERROR(check("TriggerSource " + config.trigger));
    }
    stream_ = arv_camera_create_stream(cam_, nullptr, nullptr, &err);
    if (stream_ == nullptr) return check("create stream");
    const guint payload = arv_camera_get_payload(cam_, &err);
    HC_RETURN_IF_ERROR(check("payload"));
    // Receive buffer of a few frames, as the capture daemon sets it
    // (capture/aravis_camera.cc): one payload (Aravis' AUTO) overflows on a
    // busy host and frames come out incomplete.
    if (ARV_IS_GV_STREAM(stream_)) {
      g_object_set(stream_, "socket-buffer", ARV_GV_STREAM_SOCKET_BUFFER_FIXED, "socket-buffer-size",
                   static_cast<gint>(std::max<guint>(4 * payload, 1u << 20)), nullptr);
    }
    for (int i = 0; i < config.buffers; ++i) arv_stream_push_buffer(stream_, arv_buffer_new(payload, nullptr));
    arv_camera_start_acquisition(cam_, &err);
    return check("start acquisition");
  }

  ArvCamera* cam_ = nullptr;
  ArvStream* stream_ = nullptr;
};

}  // namespace hullcast::sim::testing
