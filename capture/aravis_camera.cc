#include "capture/aravis_camera.h"

#include <algorithm>

#include <arv.h>

#include <cmath>
#include <cstring>

#include "core/log.h"

namespace hullcast::capture {
namespace {

std::string TakeError(GError** err) {
  std::string m = (*err != nullptr && (*err)->message != nullptr) ? (*err)->message : "unknown error";
  g_clear_error(err);
  return m;
}

}  // namespace

AravisCamera::AravisCamera(AravisTarget target) : target_(std::move(target)) {}
AravisCamera::~AravisCamera() { Close(); }

std::string AravisCamera::Describe() const {
  std::string s = "aravis " + (target_.address.empty() ? std::string("-") : target_.address);
  if (!target_.serial.empty()) s += " (" + target_.serial + ")";
  return s;
}

Status AravisCamera::Fail(Status s) {
  std::lock_guard<std::mutex> lock(err_mu_);
  last_error_ = s.ToString();
  return s;
}

void AravisCamera::Note(const std::string& note) {
  std::lock_guard<std::mutex> lock(err_mu_);
  for (const auto& n : notes_) if (n == note) return;
  notes_.push_back(note);
}

std::string AravisCamera::last_error() const {
  std::lock_guard<std::mutex> lock(err_mu_);
  return last_error_;
}

std::vector<std::string> AravisCamera::notes() const {
  std::lock_guard<std::mutex> lock(err_mu_);
  return notes_;
}

Status AravisCamera::Open() {
  Close();
  GError* err = nullptr;
  auto serial_of = [&](ArvCamera* cam) {
    const char* s = arv_camera_get_device_serial_number(cam, &err);
    if (err != nullptr) g_clear_error(&err);
    return std::string(s != nullptr ? s : "");
  };
  // The configured address first (direct GVCP, no discovery broadcast); the
  // serial, when set, must match. Otherwise look the serial up in the device
  // list (a discovery on every interface): DHCP may have moved the camera.
  ArvCamera* cam = nullptr;
  std::string name, open_error;
  if (!target_.address.empty()) {
    cam = arv_camera_new(target_.address.c_str(), &err);
    if (cam == nullptr) {
      open_error = TakeError(&err);
    } else if (!target_.serial.empty() && serial_of(cam) != target_.serial) {
      open_error = "device at " + target_.address + " has serial '" + serial_of(cam) + "'";
      g_clear_object(&cam);
    } else {
      name = target_.address;
    }
  }
  if (cam == nullptr && !target_.serial.empty()) {
    arv_update_device_list();
    const unsigned n = arv_get_n_devices();
    for (unsigned i = 0; i < n; ++i) {
      const char* serial = arv_get_device_serial_nbr(i);
      const char* id = arv_get_device_id(i);
      if (serial != nullptr && id != nullptr && target_.serial == serial) {
        cam = arv_camera_new(id, &err);
        if (cam == nullptr) open_error = TakeError(&err);
        else name = id;
        break;
      }
    }
    if (cam == nullptr && open_error.empty()) open_error = "no device with serial '" + target_.serial + "' found";
  }
  if (cam == nullptr) {
    if (open_error.empty()) open_error = "neither address nor serial configured";
    return Fail(UnavailableError(Describe() + ": open: " + open_error));
  }
  std::lock_guard<std::mutex> lock(mu_);
  camera_ = cam;
  device_id_ = name;
  return Status::Ok();
}

Status AravisCamera::Configure(const CameraSettings& settings) {
  HC_RETURN_IF_ERROR(settings.Validate());
  std::lock_guard<std::mutex> lock(mu_);
  if (camera_ == nullptr) return Fail(FailedPreconditionError(Describe() + ": not open"));
  settings_ = settings;
  GError* err = nullptr;
  auto check = [&](const std::string& what) -> Status {
    if (err == nullptr) return Status::Ok();
    return Fail(UnavailableError(Describe() + ": " + what + ": " + TakeError(&err)));
  };
  auto available = [&](const char* feature) {
    const bool ok = arv_camera_is_feature_available(camera_, feature, &err) != FALSE;
    if (err != nullptr) g_clear_error(&err);
    return ok;
  };
  if (acquiring_) {
    arv_camera_stop_acquisition(camera_, &err);
    HC_RETURN_IF_ERROR(check("stop acquisition"));
    acquiring_ = false;
  }
  g_clear_object(&stream_);

  arv_camera_set_pixel_format_from_string(camera_, settings.pixel_format.c_str(), &err);
  HC_RETURN_IF_ERROR(check("PixelFormat " + settings.pixel_format));
  if (settings.binning > 1) {
    if (arv_camera_is_binning_available(camera_, &err)) {
      arv_camera_set_binning(camera_, settings.binning, settings.binning, &err);
      HC_RETURN_IF_ERROR(check("binning"));
    } else {
      if (err != nullptr) g_clear_error(&err);
      Note("binning not available");
    }
  }
  if (settings.width > 0 && settings.height > 0) {
    arv_camera_set_region(camera_, settings.roi_x, settings.roi_y, settings.width, settings.height, &err);
    HC_RETURN_IF_ERROR(check("region"));
  }
  gint x = 0, y = 0, w = 0, h = 0;
  arv_camera_get_region(camera_, &x, &y, &w, &h, &err);
  HC_RETURN_IF_ERROR(check("read region"));
  if (w <= 0 || h <= 0) {
    return Fail(InvalidArgumentError(Describe() + ": zero-size region " + std::to_string(w) + "x" +
                                     std::to_string(h)));
  }
  if (settings.exposure_us > 0) {
    if (available("ExposureTime") || available("ExposureTimeAbs")) {
      arv_camera_set_exposure_time(camera_, settings.exposure_us, &err);
      HC_RETURN_IF_ERROR(check("exposure"));
    } else {
      Note("exposure not settable");
    }
  }
  if (settings.gain_db >= 0) {
    if (available("Gain") || available("GainRaw")) {
      arv_camera_set_gain(camera_, settings.gain_db, &err);
      HC_RETURN_IF_ERROR(check("gain"));
    } else {
      Note("gain not settable");
    }
  }
  arv_camera_set_acquisition_mode(camera_, ARV_ACQUISITION_MODE_CONTINUOUS, &err);
  HC_RETURN_IF_ERROR(check("AcquisitionMode"));
  if (settings.trigger == TriggerMode::kFreeRun) {
    if (available("TriggerMode")) {
      arv_camera_set_string(camera_, "TriggerMode", "Off", &err);
      HC_RETURN_IF_ERROR(check("TriggerMode Off"));
    }
    if (settings.frame_rate > 0 && available("AcquisitionFrameRate")) {
      arv_camera_set_frame_rate(camera_, settings.frame_rate, &err);
      if (err != nullptr) Note("frame rate: " + TakeError(&err));
    }
  } else {
    if (!available("TriggerMode")) return Fail(UnavailableError(Describe() + ": no TriggerMode feature"));
    if (available("TriggerSelector")) {
      arv_camera_set_string(camera_, "TriggerSelector", "FrameStart", &err);
      HC_RETURN_IF_ERROR(check("TriggerSelector FrameStart"));
    }
    arv_camera_set_string(camera_, "TriggerMode", "On", &err);
    HC_RETURN_IF_ERROR(check("TriggerMode On"));
    const char* source = settings.trigger == TriggerMode::kLine0 ? "Line0" : "Software";
    arv_camera_set_string(camera_, "TriggerSource", source, &err);
    HC_RETURN_IF_ERROR(check(std::string("TriggerSource ") + source));
  }
  // IEEE 1588: SFNC names it PtpEnable, older GigE Vision cameras GevIEEE1588.
  if (settings.enable_ptp) {
    if (available("PtpEnable")) {
      arv_camera_set_boolean(camera_, "PtpEnable", TRUE, &err);
      if (err != nullptr) Note("PtpEnable: " + TakeError(&err));
    } else if (available("GevIEEE1588")) {
      arv_camera_set_boolean(camera_, "GevIEEE1588", TRUE, &err);
      if (err != nullptr) Note("GevIEEE1588: " + TakeError(&err));
    } else {
      Note("no PTP (PtpEnable/GevIEEE1588 absent): camera timestamps are per-camera clocks");
    }
  }
  if (settings.enable_chunks) {
    if (available("ChunkModeActive")) {
      arv_camera_set_chunk_mode(camera_, TRUE, &err);
      if (err != nullptr) Note("chunks: " + TakeError(&err));
    } else {
      Note("no chunk data");
    }
  }
  const bool gv = arv_camera_is_gv_device(camera_) != FALSE;
  if (gv && settings.packet_size > 0) {
    arv_camera_gv_set_packet_size(camera_, settings.packet_size, &err);
    HC_RETURN_IF_ERROR(check("packet size"));
  }
  stream_ = arv_camera_create_stream(camera_, nullptr, nullptr, &err);
  if (stream_ == nullptr) return check("create stream").ok() ? Fail(UnavailableError(Describe() + ": no stream"))
                                                               : Status(StatusCode::kUnavailable, last_error());
  if (gv) {
    g_object_set(stream_, "packet-resend",
                 settings.packet_resend ? ARV_GV_STREAM_PACKET_RESEND_ALWAYS : ARV_GV_STREAM_PACKET_RESEND_NEVER,
                 "packet-timeout", static_cast<guint>(settings.packet_timeout_ms * 1000), "frame-retention",
                 static_cast<guint>(settings.frame_retention_ms * 1000), nullptr);
  }
  const guint payload = arv_camera_get_payload(camera_, &err);
  HC_RETURN_IF_ERROR(check("payload"));
  if (payload == 0) return Fail(InvalidArgumentError(Describe() + ": zero payload"));
  if (gv) {
    // A receive buffer of a few frames: Aravis' default (AUTO) is one
    // payload, so a frame whose packets arrive while the stream thread waits
    // for a core overflows it and comes out incomplete (loopback and a busy
    // host: every packet arrives at once). The kernel caps it at
    // net.core.rmem_max (GigE Vision hosts raise that, 4 MiB here).
    const gint bytes = static_cast<gint>(std::clamp<guint64>(4ull * payload, 1u << 20, 8u << 20));
    g_object_set(stream_, "socket-buffer", ARV_GV_STREAM_SOCKET_BUFFER_FIXED, "socket-buffer-size", bytes, nullptr);
  }
  for (int i = 0; i < settings.buffers; ++i) arv_stream_push_buffer(stream_, arv_buffer_new(payload, nullptr));
  return Status::Ok();
}

Status AravisCamera::Start() {
  std::lock_guard<std::mutex> lock(mu_);
  if (camera_ == nullptr || stream_ == nullptr) return Fail(FailedPreconditionError(Describe() + ": not configured"));
  GError* err = nullptr;
  arv_camera_start_acquisition(camera_, &err);
  if (err != nullptr) return Fail(UnavailableError(Describe() + ": start acquisition: " + TakeError(&err)));
  acquiring_ = true;
  return Status::Ok();
}

Status AravisCamera::Stop() {
  std::lock_guard<std::mutex> lock(mu_);
  if (camera_ == nullptr || !acquiring_) return Status::Ok();
  GError* err = nullptr;
  arv_camera_stop_acquisition(camera_, &err);
  acquiring_ = false;
  if (err != nullptr) return Fail(UnavailableError(Describe() + ": stop acquisition: " + TakeError(&err)));
  return Status::Ok();
}

void AravisCamera::Close() {
  std::lock_guard<std::mutex> lock(mu_);
  if (camera_ != nullptr && acquiring_) arv_camera_stop_acquisition(camera_, nullptr);
  acquiring_ = false;
  g_clear_object(&stream_);
  g_clear_object(&camera_);
}

Status AravisCamera::Trigger() {
  ArvCamera* cam = nullptr;
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (camera_ == nullptr || !acquiring_) return FailedPreconditionError(Describe() + ": not acquiring");
    // The GVCP write runs outside the lock with our own reference: against a
    // camera that stopped answering it hangs in retries for seconds, and Grab
    // (which takes the lock) must keep reporting timeouts meanwhile.
    cam = ARV_CAMERA(g_object_ref(camera_));
  }
  GError* err = nullptr;
  arv_camera_software_trigger(cam, &err);
  g_object_unref(cam);
  if (err != nullptr) return Fail(UnavailableError(Describe() + ": software trigger: " + TakeError(&err)));
  triggers_.fetch_add(1, std::memory_order_relaxed);
  return Status::Ok();
}

Result<CameraFrame> AravisCamera::Grab(const Deadline& deadline) {
  ArvStream* stream = nullptr;
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (stream_ == nullptr || !acquiring_) return FailedPreconditionError(Describe() + ": not acquiring");
    stream = stream_;
    g_object_ref(stream);  // Close() from another thread must not free it under us
  }
  const auto remaining_us = std::chrono::duration_cast<std::chrono::microseconds>(deadline.Remaining()).count();
  ArvBuffer* b = arv_stream_timeout_pop_buffer(stream, static_cast<guint64>(std::max<int64_t>(remaining_us, 1)));
  if (b == nullptr) {
    g_object_unref(stream);
    timeouts_.fetch_add(1, std::memory_order_relaxed);
    return DeadlineExceededError(Describe() + ": no frame before the deadline");
  }
  // Drain to the newest finished buffer: frames that queued up while this
  // camera's pipeline was busy are older than the one behind them, and the
  // room is live (handing them out oldest first makes every later view late
  // too). The passed-over ones go back to the pool, counted.
  uint64_t skipped = 0;
  for (ArvBuffer* newer = arv_stream_try_pop_buffer(stream); newer != nullptr;
       newer = arv_stream_try_pop_buffer(stream)) {
    arv_stream_push_buffer(stream, b);
    b = newer;
    ++skipped;
  }
  CameraFrame f;
  f.skipped_before = skipped;
  f.host_wall_ns = WallNanos();
  f.host_monotonic_ns = MonotonicNanos();
  // When the frame reached the host: Aravis' receive thread stamps the leader
  // (host wall clock). A frame may wait in the output queue long after that
  // while this camera's pipeline is busy; the frame-id checks want the former.
  const int64_t received_wall = static_cast<int64_t>(arv_buffer_get_system_timestamp(b));
  if (received_wall > 0 && received_wall <= f.host_wall_ns) {
    f.host_monotonic_ns -= f.host_wall_ns - received_wall;
    f.host_wall_ns = received_wall;
  }
  f.device_frame_id = arv_buffer_get_frame_id(b);
  f.camera_timestamp_ns = static_cast<int64_t>(arv_buffer_get_timestamp(b));
  f.exposure_us = settings_.exposure_us;
  f.gain_db = settings_.gain_db;
  const ArvBufferStatus status = arv_buffer_get_status(b);
  f.complete = status == ARV_BUFFER_STATUS_SUCCESS;
  if (f.complete && arv_buffer_get_payload_type(b) != ARV_BUFFER_PAYLOAD_TYPE_IMAGE &&
      arv_buffer_get_payload_type(b) != ARV_BUFFER_PAYLOAD_TYPE_CHUNK_DATA) {
    f.complete = false;
  }
  if (f.complete) {
    gint x = 0, y = 0, w = 0, h = 0;
    arv_buffer_get_image_region(b, &x, &y, &w, &h);
    f.width = w;
    f.height = h;
    const ArvPixelFormat pf = arv_buffer_get_image_pixel_format(b);
    switch (pf) {
      case ARV_PIXEL_FORMAT_MONO_8: f.pixel_format = "Mono8"; break;
      case ARV_PIXEL_FORMAT_MONO_16: f.pixel_format = "Mono16"; break;  // named, then refused by FrameToImage
      case ARV_PIXEL_FORMAT_RGB_8_PACKED: f.pixel_format = "RGB8"; break;
      case ARV_PIXEL_FORMAT_BGR_8_PACKED: f.pixel_format = "BGR8"; break;
      case ARV_PIXEL_FORMAT_BAYER_RG_8: f.pixel_format = "BayerRG8"; break;
      case ARV_PIXEL_FORMAT_BAYER_GR_8: f.pixel_format = "BayerGR8"; break;
      case ARV_PIXEL_FORMAT_BAYER_GB_8: f.pixel_format = "BayerGB8"; break;
      case ARV_PIXEL_FORMAT_BAYER_BG_8: f.pixel_format = "BayerBG8"; break;
      case ARV_PIXEL_FORMAT_YUV_422_YUYV_PACKED: f.pixel_format = "YUYV"; break;
      default: {
        char buf[32];
        std::snprintf(buf, sizeof(buf), "PFNC 0x%08x", static_cast<unsigned>(pf));
        f.pixel_format = buf;
      }
    }
    size_t size = 0;
    const auto* d = static_cast<const uint8_t*>(arv_buffer_get_image_data(b, &size));
    if (d != nullptr) f.data.assign(d, d + size);
    completed_.fetch_add(1, std::memory_order_relaxed);
  } else {
    failures_.fetch_add(1, std::memory_order_relaxed);
  }
  arv_stream_push_buffer(stream, b);
  g_object_unref(stream);
  return f;
}

CameraStats AravisCamera::stats() const {
  CameraStats s;
  s.completed = completed_.load();
  s.failures = failures_.load();
  s.timeouts = timeouts_.load();
  s.triggers = triggers_.load();
  std::lock_guard<std::mutex> lock(mu_);
  if (stream_ != nullptr) {
    guint64 completed = 0, failures = 0, underruns = 0;
    arv_stream_get_statistics(stream_, &completed, &failures, &underruns);
    s.underruns = underruns;
    if (ARV_IS_GV_STREAM(stream_)) {
      guint64 resent = 0, missing = 0;
      arv_gv_stream_get_statistics(ARV_GV_STREAM(stream_), &resent, &missing);
      s.resent_packets = resent;
      s.missing_packets = missing;
    }
  }
  return s;
}

std::vector<CameraInfo> ListAravisCameras() {
  std::vector<CameraInfo> out;
  arv_update_device_list();
  const unsigned n = arv_get_n_devices();
  auto str = [](const char* s) { return s != nullptr ? std::string(s) : std::string(); };
  for (unsigned i = 0; i < n; ++i) {
    CameraInfo c;
    c.backend = "aravis";
    c.id = str(arv_get_device_id(i));
    c.address = str(arv_get_device_address(i));
    c.serial = str(arv_get_device_serial_nbr(i));
    c.vendor = str(arv_get_device_vendor(i));
    c.model = str(arv_get_device_model(i));
    c.protocol = str(arv_get_device_protocol(i));
    out.push_back(std::move(c));
  }
  return out;
}

}  // namespace hullcast::capture
