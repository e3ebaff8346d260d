#include "capture/capture_daemon.h"

#include <pthread.h>

#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <filesystem>

#include <zmq.hpp>

#include "capture/aravis_camera.h"
#include "capture/frame_convert.h"
#include "capture/sync.h"
#include "capture/usb_hotplug.h"
#include "capture/v4l2_camera.h"
#include "core/clock.h"
#include "core/log.h"
#include "core/transport.h"
#include "proto/convert.h"
#include "proto/messages.h"

namespace hullcast::capture {
namespace {

template <typename T>
Status Read(const YAML::Node& node, const std::string& key, const std::string& where, T* out) {
  return ReadOptional(node, key, where, out);
}

}  // namespace

const char* CameraClockName(CameraClock clock) { return clock == CameraClock::kRoom ? "room" : "own"; }

Status CaptureOptions::Validate() const {
  if (!(exposure_tolerance > 0 && exposure_tolerance < 0.5)) {
    return InvalidArgumentError("capture.exposure_tolerance must be in (0, 0.5)");
  }
  if (!(frame_rate > 0 && frame_rate <= 1000)) return InvalidArgumentError("capture.frame_rate must be in (0, 1000]");
  if (!(slot_tolerance > 0 && slot_tolerance < 0.5)) return InvalidArgumentError("capture.slot_tolerance must be in (0, 0.5)");
  HC_RETURN_IF_ERROR(camera.Validate().WithContext("capture.camera"));
  HC_RETURN_IF_ERROR(background.Validate().WithContext("capture.background"));
  HC_RETURN_IF_ERROR(silhouette.Validate().WithContext("capture.silhouette"));
  HC_RETURN_IF_ERROR(jpeg.Validate().WithContext("capture.jpeg"));
  if (learn_frames < 2) return InvalidArgumentError("capture.learn_frames must be >= 2");
  if (down_after_ms < 10 || reopen_after_ms < down_after_ms) {
    return InvalidArgumentError("capture: need 10 <= down_after_ms <= reopen_after_ms");
  }
  if (reopen_backoff_ms < 1 || reopen_backoff_max_ms < reopen_backoff_ms) {
    return InvalidArgumentError("capture: need 1 <= reopen_backoff_ms <= reopen_backoff_max_ms");
  }
  if (health_period_ms < 10 || grab_timeout_ms < 1 || late_ms < 1) {
    return InvalidArgumentError("capture: health_period_ms >= 10, grab_timeout_ms >= 1, late_ms >= 1");
  }
  if (startup_wait_ms < 0) return InvalidArgumentError("capture.startup_wait_ms must be >= 0");
  if (grab_timeout_ms >= down_after_ms) return InvalidArgumentError("capture: grab_timeout_ms must be < down_after_ms");
  return Status::Ok();
}

Result<CaptureOptions> CaptureOptions::FromConfig(const StudioConfig& config) {
  CaptureOptions o;
  o.frame_rate = config.frame_rate;
  o.camera.frame_rate = config.frame_rate;
  const YAML::Node& n = config.capture;
  const std::string w = config.source + ": capture";
  // A simulated room (a sim: section: `hullcast studio` serves its cameras with
  // `sim --serve`) has cameras that stamp this host's wall clock, i.e. exactly
  // PTP-synchronised ones (simulator/gv_server.cc); a real room says what its
  // cameras do (camera_clock: room for PTP cameras in the hosts' time base).
  if (config.sim.IsMap() && config.sim.size() > 0) o.camera_clock = CameraClock::kRoom;
  if (n && n.IsMap()) {
    std::string trigger, origin;
    HC_RETURN_IF_ERROR(Read(n, "trigger", w, &trigger));
    if (!trigger.empty()) {
      auto t = ParseTriggerMode(trigger);
      if (!t.ok()) return t.status().WithContext(w + ".trigger");
      o.trigger = *t;
    }
    HC_RETURN_IF_ERROR(Read(n, "frame_id_origin", w, &origin));
    if (origin == "wall") o.frame_id_origin = FrameIdOrigin::kWall;
    else if (!origin.empty() && origin != "start") return InvalidArgumentError(w + ".frame_id_origin: '" + origin + "' is not start or wall");
    HC_RETURN_IF_ERROR(Read(n, "frame_rate", w, &o.frame_rate));
    HC_RETURN_IF_ERROR(Read(n, "slot_tolerance", w, &o.slot_tolerance));
    HC_RETURN_IF_ERROR(Read(n, "exposure_tolerance", w, &o.exposure_tolerance));
    std::string camera_clock;
    HC_RETURN_IF_ERROR(Read(n, "camera_clock", w, &camera_clock));
    if (camera_clock == "room") o.camera_clock = CameraClock::kRoom;
    else if (camera_clock == "own") o.camera_clock = CameraClock::kOwn;
    else if (!camera_clock.empty()) {
      return InvalidArgumentError(w + ".camera_clock: '" + camera_clock + "' is not own or room");
    }
    HC_RETURN_IF_ERROR(Read(n, "background_dir", w, &o.background_dir));
    HC_RETURN_IF_ERROR(Read(n, "learn_frames", w, &o.learn_frames));
    HC_RETURN_IF_ERROR(Read(n, "send_jpeg", w, &o.send_jpeg));
    HC_RETURN_IF_ERROR(Read(n, "down_after_ms", w, &o.down_after_ms));
    HC_RETURN_IF_ERROR(Read(n, "reopen_after_ms", w, &o.reopen_after_ms));
    HC_RETURN_IF_ERROR(Read(n, "reopen_backoff_ms", w, &o.reopen_backoff_ms));
    HC_RETURN_IF_ERROR(Read(n, "reopen_backoff_max_ms", w, &o.reopen_backoff_max_ms));
    HC_RETURN_IF_ERROR(Read(n, "health_period_ms", w, &o.health_period_ms));
    HC_RETURN_IF_ERROR(Read(n, "grab_timeout_ms", w, &o.grab_timeout_ms));
    HC_RETURN_IF_ERROR(Read(n, "late_ms", w, &o.late_ms));
    HC_RETURN_IF_ERROR(Read(n, "startup_wait_ms", w, &o.startup_wait_ms));
    if (const YAML::Node c = n["camera"]; c && c.IsMap()) {
      const std::string cw = w + ".camera";
      HC_RETURN_IF_ERROR(Read(c, "roi_x", cw, &o.camera.roi_x));
      HC_RETURN_IF_ERROR(Read(c, "roi_y", cw, &o.camera.roi_y));
      HC_RETURN_IF_ERROR(Read(c, "width", cw, &o.camera.width));
      HC_RETURN_IF_ERROR(Read(c, "height", cw, &o.camera.height));
      HC_RETURN_IF_ERROR(Read(c, "binning", cw, &o.camera.binning));
      HC_RETURN_IF_ERROR(Read(c, "exposure_us", cw, &o.camera.exposure_us));
      HC_RETURN_IF_ERROR(Read(c, "gain_db", cw, &o.camera.gain_db));
      HC_RETURN_IF_ERROR(Read(c, "buffers", cw, &o.camera.buffers));
      HC_RETURN_IF_ERROR(Read(c, "packet_resend", cw, &o.camera.packet_resend));
      HC_RETURN_IF_ERROR(Read(c, "packet_timeout_ms", cw, &o.camera.packet_timeout_ms));
      HC_RETURN_IF_ERROR(Read(c, "frame_retention_ms", cw, &o.camera.frame_retention_ms));
      HC_RETURN_IF_ERROR(Read(c, "packet_size", cw, &o.camera.packet_size));
      HC_RETURN_IF_ERROR(Read(c, "enable_ptp", cw, &o.camera.enable_ptp));
      HC_RETURN_IF_ERROR(Read(c, "enable_chunks", cw, &o.camera.enable_chunks));
    }
    if (const YAML::Node b = n["background"]; b && b.IsMap()) {
      const std::string bw = w + ".background";
      std::string mode;
      HC_RETURN_IF_ERROR(Read(b, "mode", bw, &mode));
      if (mode == "statistical") o.background.mode = BackgroundMode::kStatistical;
      else if (mode == "chroma_key") o.background.mode = BackgroundMode::kChromaKey;
      else if (mode == "combined") o.background.mode = BackgroundMode::kCombined;
      else if (!mode.empty()) return InvalidArgumentError(bw + ".mode: '" + mode + "' is not statistical, chroma_key, combined");
      HC_RETURN_IF_ERROR(Read(b, "chroma_threshold", bw, &o.background.chroma_threshold));
      HC_RETURN_IF_ERROR(Read(b, "min_brightness", bw, &o.background.min_brightness));
      HC_RETURN_IF_ERROR(Read(b, "max_brightness", bw, &o.background.max_brightness));
      HC_RETURN_IF_ERROR(Read(b, "adaptation_rate", bw, &o.background.adaptation_rate));
      HC_RETURN_IF_ERROR(Read(b, "adaptation_rows", bw, &o.background.adaptation_rows));
    }
    if (const YAML::Node s = n["silhouette"]; s && s.IsMap()) {
      const std::string sw = w + ".silhouette";
      HC_RETURN_IF_ERROR(Read(s, "simplify_tolerance_px", sw, &o.silhouette.simplify_tolerance_px));
      HC_RETURN_IF_ERROR(Read(s, "open_radius", sw, &o.silhouette.cleanup.open_radius));
      HC_RETURN_IF_ERROR(Read(s, "close_radius", sw, &o.silhouette.cleanup.close_radius));
      HC_RETURN_IF_ERROR(Read(s, "min_component_area", sw, &o.silhouette.cleanup.min_component_area));
      HC_RETURN_IF_ERROR(Read(s, "max_hole_area", sw, &o.silhouette.cleanup.max_hole_area));
    }
    if (const YAML::Node j = n["jpeg"]; j && j.IsMap()) {
      HC_RETURN_IF_ERROR(Read(j, "quality", w + ".jpeg", &o.jpeg.quality));
      HC_RETURN_IF_ERROR(Read(j, "downscale", w + ".jpeg", &o.jpeg.downscale));
    }
  }
  o.camera.frame_rate = o.frame_rate;
  o.camera.trigger = o.trigger;
  HC_RETURN_IF_ERROR(o.Validate());
  return o;
}

Result<std::unique_ptr<CameraDevice>> MakeCamera(const CameraConfig& camera) {
  if (camera.backend == "aravis") {
    return std::unique_ptr<CameraDevice>(new AravisCamera({camera.address, camera.serial}));
  }
  if (camera.backend == "v4l2") {
    return std::unique_ptr<CameraDevice>(new V4l2Camera(camera.address));
  }
  return InvalidArgumentError("camera " + camera.id + ": backend '" + camera.backend +
                              "' has no capture driver (serve simulated cameras with `hullcast sim --serve` "
                              "and use the config it writes)");
}

// ---------------------------------------------------------------------------

namespace {

// The room's trigger clock: tick n at wall time epoch + n·period, on the grid
// of the period (kWall: epoch 0, tick n is wall time n·period, shared by every
// host under NTP/PTP; kStart: tick 0 is the next grid point after Start, so the
// exposure slots of PTP cameras (capture/sync.h ExposureSlotter) and the
// simulator's trigger clock (simulator/gv_server.cc) agree on the instants in
// both modes). Waits are on the wall clock: the instants are wall-clock times,
// and a PTP camera stamps its exposures in that time base, so a monotonic
// clock that drifts from it (NTP slewing) would move the triggers away from
// their slots. Every camera's trigger thread sleeps until the next tick's
// instant itself (one wake-up, no hop through a clock thread: on a loaded
// host each wake-up can cost a time slice), so all cameras get trigger n at
// the same instant.
class TickClock {
 public:
  // Starts the ticks (at the next grid point) and returns at once; the trigger
  // threads do the waiting.
  void Start(double rate_hz, FrameIdOrigin origin) {
    const int64_t period = static_cast<int64_t>(1e9 / rate_hz);
    const int64_t next_slot = WallNanos() / period + 1;
    std::lock_guard<std::mutex> lock(mu_);
    period_ = period;
    first_ = origin == FrameIdOrigin::kWall ? next_slot : 0;
    epoch_wall_ = origin == FrameIdOrigin::kWall ? 0 : next_slot * period;
    started_ = true;
    cv_.notify_all();
  }
  // The next tick after `last` once its instant has come — the newest one due
  // when this thread is late (ticks in between are skipped: the caller counts
  // them) — or -1 when stopping.
  int64_t WaitAfter(int64_t last, const std::atomic<bool>* stop) {
    std::unique_lock<std::mutex> lock(mu_);
    cv_.wait(lock, [&] { return stop->load() || started_; });
    if (stop->load()) return -1;
    const int64_t next = std::max(last + 1, first_);
    const int64_t target = epoch_wall_ + next * period_;
    for (int64_t wall = WallNanos(); wall < target; wall = WallNanos()) {
      const auto at = std::chrono::steady_clock::time_point(std::chrono::nanoseconds(MonotonicNanos() + target - wall));
      if (cv_.wait_until(lock, at, [&] { return stop->load(); })) return -1;
    }
    const int64_t due = (WallNanos() - epoch_wall_) / period_;
    return std::max(next, due);
  }
  void Wake() {
    std::lock_guard<std::mutex> lock(mu_);
    cv_.notify_all();
  }
  bool started() {
    std::lock_guard<std::mutex> lock(mu_);
    return started_;
  }
  // The room instant of tick n on the wall clock, once ticking.
  int64_t WallOf(int64_t n) {
    std::lock_guard<std::mutex> lock(mu_);
    return epoch_wall_ + n * period_;
  }
  // The same on the monotonic clock (as the ledger keeps its times).
  int64_t InstantOf(int64_t n) { return WallOf(n) - WallNanos() + MonotonicNanos(); }
  int64_t period_ns() {
    std::lock_guard<std::mutex> lock(mu_);
    return period_;
  }

 private:
  std::mutex mu_;
  std::condition_variable cv_;
  bool started_ = false;
  int64_t period_ = 0, first_ = 0, epoch_wall_ = 0;
};

struct CameraState {
  CameraConfig config;
  int index = 0;
  std::unique_ptr<CameraDevice> device;
  std::atomic<bool> acquiring{false};
  std::mutex mu;  // guards everything below
  TriggerLedger ledger;                 // software trigger, camera_clock own
  ExposureSlotter exposure;             // software trigger, camera_clock room
  std::unique_ptr<TimestampSlotter> slotter;  // Line0 / free run
  std::deque<int64_t> publish_times;  // monotonic, last second (fps)
  CameraHealthSnapshot health;
  BackgroundModel model;
  int64_t model_wall_ns = 0;
  int learn_remaining = 0;
  std::vector<cv::Mat> learning;
  uint64_t dropped_since_publish = 0;
  // Since when a frame is overdue (monotonic; 0 = none expected): with software
  // trigger from the first trigger sent after the last frame, so a camera that
  // is simply not being triggered yet (waiting for the others at startup) is not
  // taken for a silent one.
  int64_t overdue_since = 0;
  std::thread trigger_thread, pipeline_thread;
};

}  // namespace

struct CaptureDaemon::Impl {
  StudioConfig config;
  CaptureOptions options;
  CameraFactory factory;
  std::vector<std::unique_ptr<CameraState>> cameras;
  std::mutex pub_mu;
  zmq::socket_t pub;
  std::string pub_endpoint;
  std::mutex health_mu;
  zmq::socket_t health_pub;
  std::string health_endpoint;
  std::atomic<bool> stop{false};
  bool started = false;
  TickClock clock;
  std::thread clock_thread, health_thread, control_thread;
  std::mutex sleep_mu;
  std::condition_variable sleep_cv;
  UsbHotplug hotplug;
  std::string hotplug_note;  // why USB hotplug is not in use ("" when it is, or no USB camera)
  std::atomic<uint64_t> usb_arrivals{0};

  std::shared_ptr<spdlog::logger> log = Log("capture");

  // Waits up to `ms` unless stopping; false when stopping.
  bool SleepFor(int ms) {
    std::unique_lock<std::mutex> lock(sleep_mu);
    sleep_cv.wait_for(lock, std::chrono::milliseconds(ms), [&] { return stop.load(); });
    return !stop.load();
  }
  // Reopen backoff: cut short by a USB arrival (a replugged camera).
  bool BackoffFor(int ms) {
    const uint64_t arrivals = usb_arrivals.load();
    std::unique_lock<std::mutex> lock(sleep_mu);
    sleep_cv.wait_for(lock, std::chrono::milliseconds(ms),
                      [&] { return stop.load() || usb_arrivals.load() != arrivals; });
    return !stop.load();
  }

  // Software trigger with the cameras on the room clock: ids from exposure stamps.
  bool room_clock() const {
    return options.trigger == TriggerMode::kSoftware && options.camera_clock == CameraClock::kRoom;
  }
  // Software-trigger triggers sent and not answered yet (caller holds c.mu).
  size_t PendingTriggers(const CameraState& c) const {
    return room_clock() ? c.exposure.pending() : c.ledger.pending();
  }
  const SyncCounters& Counters(const CameraState& c) const {
    if (options.trigger != TriggerMode::kSoftware) return c.slotter->counters();
    return room_clock() ? c.exposure.counters() : c.ledger.counters();
  }

  void Error(CameraState& c, const Status& s) {
    std::lock_guard<std::mutex> lock(c.mu);
    ++c.health.errors;
    c.health.last_error = s.ToString();
  }

  Status OpenCamera(CameraState& c) {
    c.acquiring = false;
    HC_RETURN_IF_ERROR(c.device->Open());
    CameraSettings s = options.camera;
    s.pixel_format = c.config.pixel_format.empty() ? s.pixel_format : c.config.pixel_format;
    Status st = c.device->Configure(s);
    if (!st.ok()) {
      c.device->Close();
      return st;
    }
    for (const auto& note : c.device->notes()) log->info("{}: {}", c.config.id, note);
    {
      std::lock_guard<std::mutex> lock(c.mu);
      c.ledger.Reset();
      c.exposure.Reset();
    }
    st = c.device->Start();
    if (!st.ok()) {
      c.device->Close();
      return st;
    }
    c.acquiring = true;
    return Status::Ok();
  }

  void TriggerLoop(CameraState& c) {
    int64_t last = -1;
    while (!stop.load()) {
      const int64_t n = clock.WaitAfter(last, &stop);
      if (n < 0) break;
      if (last >= 0 && n > last + 1 && c.acquiring.load()) {
        // Ticks this thread slept through (its previous write hung, or the
        // host did not run it): not sent, their views missing.
        std::lock_guard<std::mutex> lock(c.mu);
        c.health.late_triggers += static_cast<uint64_t>(n - last - 1);
        c.dropped_since_publish += static_cast<uint64_t>(n - last - 1);
      }
      last = n;
      if (!c.acquiring.load()) continue;
      const int64_t t = MonotonicNanos();
      const int64_t t_wall = WallNanos();
      const int64_t instant = clock.InstantOf(n);
      if (t - instant > static_cast<int64_t>(options.exposure_tolerance * clock.period_ns())) {
        // This thread woke too late (a loaded host): a trigger sent now would
        // expose nearer another instant than the other cameras' trigger n, and
        // its frame would not be given id n anyway. Not sent; its view is
        // missing (the assembler hears it via dropped_before).
        std::lock_guard<std::mutex> lock(c.mu);
        ++c.health.late_triggers;
        ++c.dropped_since_publish;
        continue;
      }
      // Recorded before the trigger goes out: the frame may come back before
      // Trigger() returns. Taken back if the GVCP write failed (the camera
      // never saw it).
      {
        std::lock_guard<std::mutex> lock(c.mu);
        if (room_clock()) {
          // The exposure stamp names the instant: no anchoring, every tick goes out.
          c.exposure.Sent(static_cast<uint64_t>(n), t_wall);
        } else if (c.ledger.WantsLockstep() && c.ledger.pending() > 0) {
          // Not anchored yet: one trigger in flight until it is answered (or
          // expires), so the anchor is unambiguous (capture/sync.h).
          ++c.health.lockstep_skips;
          ++c.dropped_since_publish;
          continue;
        } else {
          c.ledger.Sent(static_cast<uint64_t>(n), t, instant);
        }
        // Overdue from the attempt: a camera that is away makes the write itself
        // hang in GVCP retries and fail, and must still be reported within 1 s.
        if (c.overdue_since == 0) c.overdue_since = t;
      }
      Status s = c.device->Trigger();
      const int64_t acked = MonotonicNanos();
      if (log->should_log(spdlog::level::trace)) {
        log->trace("{}: trigger {} woke {:.2f} ms after its instant, write took {:.2f} ms", c.config.id, n,
                   (t - instant) / 1e6, (acked - t) / 1e6);
      }
      std::lock_guard<std::mutex> lock(c.mu);
      if (s.ok()) {
        if (!room_clock()) c.ledger.Acked(static_cast<uint64_t>(n), acked);
        ++c.health.triggers;
      } else {
        if (!room_clock()) c.ledger.Unsend(static_cast<uint64_t>(n));
        c.health.last_error = s.ToString();
        log->debug("{}: trigger {} failed: {}", c.config.id, n, s.ToString());
      }
    }
  }

  void MarkDown(CameraState& c, const std::string& why) {
    std::lock_guard<std::mutex> lock(c.mu);
    if (c.health.up) {
      c.health.up = false;
      c.health.down_since_wall_ns = WallNanos();
      log->warn("{}: down ({})", c.config.id, why);
    }
    if (!why.empty()) c.health.last_error = why;
  }

  void PipelineLoop(CameraState& c) {
    SilhouetteExtractor extractor(options.silhouette);
    cv::Mat image, mask;
    SilhouetteResult result;
    JpegImage jpeg;
    int backoff = options.reopen_backoff_ms;
    int64_t down_since_mono = 0;
    while (!stop.load()) {
      if (!c.acquiring.load()) {
        Status s = OpenCamera(c);
        if (!s.ok()) {
          Error(c, s);
          MarkDown(c, s.ToString());
          log->warn("{}: open failed ({}), retry in {} ms", c.config.id, s.ToString(), backoff);
          if (!BackoffFor(backoff)) break;
          backoff = std::min(backoff * 2, options.reopen_backoff_max_ms);
          continue;
        }
        backoff = options.reopen_backoff_ms;
        std::lock_guard<std::mutex> lock(c.mu);
        c.health.open = true;
        ++c.health.reopens;
        c.overdue_since = options.trigger == TriggerMode::kSoftware ? 0 : MonotonicNanos();
        down_since_mono = 0;
        log->info("{}: acquiring ({})", c.config.id, c.device->Describe());
      }
      auto grabbed = c.device->Grab(Deadline(std::chrono::milliseconds(options.grab_timeout_ms)));
      const int64_t now = MonotonicNanos();
      if (!grabbed.ok() && options.trigger == TriggerMode::kSoftware) {
        // Triggers unanswered past the late limit are lost (and a camera in
        // lockstep gets its next trigger).
        std::lock_guard<std::mutex> lock(c.mu);
        c.dropped_since_publish += room_clock() ? c.exposure.ExpireOlderThan(WallNanos(), c.exposure.options().late_ns)
                                                : c.ledger.ExpireOlderThan(now, c.ledger.options().late_ns);
      }
      if (!grabbed.ok()) {
        int64_t overdue = 0;
        {
          std::lock_guard<std::mutex> lock(c.mu);
          overdue = c.overdue_since;
        }
        const int64_t silent_ms = overdue == 0 ? 0 : (now - overdue) / 1000000;
        if (grabbed.status().code() != StatusCode::kDeadlineExceeded) Error(c, grabbed.status());
        if (silent_ms >= options.down_after_ms) {
          MarkDown(c, "no frame for " + std::to_string(silent_ms) + " ms");
          if (down_since_mono == 0) down_since_mono = now;
          if ((now - down_since_mono) / 1000000 >= options.reopen_after_ms - options.down_after_ms) {
            // GigE cameras that stopped answering: close the session and reopen
            // (with backoff) — a rebooted camera has lost its configuration.
            c.acquiring = false;
            c.device->Close();
            std::lock_guard<std::mutex> lock(c.mu);
            c.health.open = false;
          }
        }
        continue;
      }
      CameraFrame& frame = *grabbed;
      std::optional<uint64_t> id;
      {
        std::lock_guard<std::mutex> lock(c.mu);
        down_since_mono = 0;
        if (!c.health.up) {
          c.health.up = true;
          log->info("{}: up", c.config.id);
        }
        const auto& k0 = Counters(c);
        const uint64_t before = k0.lost + k0.mismatched + k0.late + k0.duplicates;
        c.health.skipped += frame.skipped_before;
        c.dropped_since_publish += frame.skipped_before;
        if (room_clock()) {
          // The exposure stamp (room clock) names the instant; the arrival is
          // Aravis' receive stamp on the same clock.
          if (frame.camera_timestamp_ns <= 0) {
            ++c.health.failures;
            c.health.last_error = "no camera timestamp (camera_clock: room needs one)";
          } else {
            id = c.exposure.Arrived(frame.camera_timestamp_ns, frame.host_wall_ns);
            if (!id.has_value()) {
              const SyncCounters& k1 = c.exposure.counters();
              if (k1.mismatched + k1.duplicates > 0 && (k1.mismatched + k1.duplicates) % 200 == 1) {
                // Rare for a camera on the room clock (a stale frame after a
                // reopen); steady for one whose clock is not: say so, once in a while.
                log->warn("{}: frame without an id ({}): {} such frames so far; exposure {:.3f} ms before arrival "
                          "(camera_clock: room needs PTP cameras in the hosts' time base)",
                          c.config.id, c.exposure.last_reason(), k1.mismatched + k1.duplicates,
                          (frame.host_wall_ns - frame.camera_timestamp_ns) / 1e6);
              } else if (log->should_log(spdlog::level::debug)) {
                log->debug("{}: no id ({}): exposed {:.3f} ms after the instant {}, arrived {:.3f} ms later",
                           c.config.id, c.exposure.last_reason(),
                           std::fmod(static_cast<double>(frame.camera_timestamp_ns - clock.WallOf(0)),
                                     static_cast<double>(clock.period_ns())) / 1e6,
                           (frame.camera_timestamp_ns - clock.WallOf(0)) / clock.period_ns(),
                           (frame.host_wall_ns - frame.camera_timestamp_ns) / 1e6);
              }
            }
            (void)c.exposure.ExpireOlderThan(WallNanos(), c.exposure.options().late_ns);  // counted in `lost` below
          }
        } else if (options.trigger == TriggerMode::kSoftware) {
          // The arrival is when the frame reached the host (the receiver's
          // stamp), not when this thread got round to it: a backlog here says
          // nothing about which trigger the camera answered.
          FrameArrival a;
          a.block_id = frame.device_frame_id;
          a.arrival_ns = frame.host_monotonic_ns != 0 ? std::min(frame.host_monotonic_ns, now) : now;
          if (frame.camera_timestamp_ns != 0) a.camera_ns = frame.camera_timestamp_ns;
          id = c.ledger.Arrived(a);
          if (!id.has_value() && log->should_log(spdlog::level::debug)) {
            // Room time: ms since tick 0 (the camera clock read as host wall time).
            const int64_t t0 = clock.InstantOf(0), wall_minus_mono = WallNanos() - MonotonicNanos();
            log->debug("{}: no id for block {} ({}): arrived at {:.1f} ms, exposed at {:.1f} ms of the room "
                       "(pending {}, exposure offset {:.3f} ms, latency floor {:.3f} ms)",
                       c.config.id, a.block_id, c.ledger.last_reason(), (a.arrival_ns - t0) / 1e6,
                       (a.camera_ns.value_or(0) - wall_minus_mono - t0) / 1e6, c.ledger.pending(),
                       (c.ledger.exposure_offset_ns().value_or(0) - wall_minus_mono) / 1e6,
                       c.ledger.arrival_latency_ns().value_or(-1) / 1e6);
          }
          (void)c.ledger.ExpireOlderThan(now, c.ledger.options().late_ns);  // counted in `lost` below
        } else {
          // Camera timestamps are a shared clock under PTP (camera_clock:
          // room); otherwise the host's arrival time (NTP) is, minus nothing:
          // transfer latency is well below the slot tolerance at studio rates.
          id = c.slotter->Assign(options.camera_clock == CameraClock::kRoom && frame.camera_timestamp_ns > 0
                                     ? frame.camera_timestamp_ns
                                     : frame.host_wall_ns);
        }
        // Still waiting for frames of triggers already sent (one may hang in
        // GVCP retries, so no new attempt restarts the timer): overdue from now.
        c.overdue_since = options.trigger != TriggerMode::kSoftware || PendingTriggers(c) > 0 ? now : 0;
        const auto& k = Counters(c);
        c.dropped_since_publish += (k.lost + k.mismatched + k.late + k.duplicates) - before;
        c.health.last_frame_wall_ns = frame.host_wall_ns;
      }
      if (!id.has_value()) continue;
      if (options.trigger == TriggerMode::kSoftware &&
          WallNanos() - clock.WallOf(static_cast<int64_t>(*id)) > static_cast<int64_t>(options.late_ms) * 1000000) {
        // Its instant is longer ago than the late limit (this thread fell
        // behind): a view that old is no use to a live room, and processing it
        // would only make the next ones late too.
        std::lock_guard<std::mutex> lock(c.mu);
        ++c.health.stale;
        ++c.dropped_since_publish;
        continue;
      }
      if (!frame.complete) {
        std::lock_guard<std::mutex> lock(c.mu);
        ++c.health.failures;
        ++c.dropped_since_publish;
        c.health.last_error = "incomplete frame " + std::to_string(*id);
        continue;
      }
      Status s = FrameToImage(frame, &image);
      if (!s.ok()) {
        std::lock_guard<std::mutex> lock(c.mu);
        ++c.health.failures;
        ++c.dropped_since_publish;
        c.health.last_error = s.ToString();
        log->debug("{}: frame {} dropped: {}", c.config.id, *id, s.ToString());
        continue;
      }
      const ImageView view{image.data, image.cols, image.rows, image.channels(), image.step};
      // Background learning: the next K frames of the empty stage.
      bool have_model = false;
      {
        std::lock_guard<std::mutex> lock(c.mu);
        if (c.learn_remaining > 0) {
          c.learning.push_back(image.clone());
          if (--c.learn_remaining == 0) {
            std::vector<ImageView> views;
            for (const auto& m : c.learning) views.push_back({m.data, m.cols, m.rows, m.channels(), m.step});
            auto model = BackgroundModel::Learn(views, options.background);
            c.learning.clear();
            if (model.ok()) {
              c.model = std::move(model).value();
              c.model_wall_ns = WallNanos();
              const std::string path = options.background_dir + "/" + c.config.id + ".hcbg";
              std::error_code ec;
              std::filesystem::create_directories(options.background_dir, ec);
              Status saved = c.model.Save(path);
              if (!saved.ok()) {
                ++c.health.errors;
                c.health.last_error = saved.ToString();
              }
              log->info("{}: background learnt from {} frames{}", c.config.id, views.size(),
                        saved.ok() ? ", saved to " + path : "");
            } else {
              ++c.health.errors;
              c.health.last_error = model.status().ToString();
            }
          }
          continue;
        }
        have_model = !c.model.empty();
        if (have_model && (c.model.width() != image.cols || c.model.height() != image.rows ||
                           c.model.channels() != image.channels())) {
          ++c.health.failures;
          ++c.dropped_since_publish;
          c.health.last_error = "background model " + std::to_string(c.model.width()) + "x" +
                                std::to_string(c.model.height()) + " does not fit the image";
          continue;
        }
      }
      if (!have_model) {
        std::lock_guard<std::mutex> lock(c.mu);
        ++c.dropped_since_publish;
        c.health.last_error = "no background model (learn it: --learn-background)";
        continue;
      }
      // The model is only replaced by this thread (learning above), so it can
      // be used without the lock.
      s = extractor.Process(c.model, view, &mask, &result);
      if (!s.ok()) {
        Error(c, s);
        continue;
      }
      v1::SilhouetteFrame msg;
      msg.set_schema_version(1);
      msg.set_camera_id(c.config.id);
      msg.set_camera_index(static_cast<uint32_t>(c.index));
      msg.set_frame_id(*id);
      msg.set_exposure_camera_ns(frame.camera_timestamp_ns);
      msg.set_receive_wall_ns(frame.host_wall_ns);
      msg.set_width(static_cast<uint32_t>(image.cols));
      msg.set_height(static_cast<uint32_t>(image.rows));
      proto::SilhouetteToProto(result.silhouette, &msg);
      bool border = false;
      for (const auto& p : result.silhouette) {
        for (const auto& q : p.outer) {
          // Crack vertices of a border pixel sit half a pixel outside the centres.
          border = border || q.x() <= 0 || q.y() <= 0 || q.x() >= image.cols - 1 || q.y() >= image.rows - 1;
        }
      }
      msg.set_touches_border(border);
      if (options.send_jpeg) {
        s = EncodeJpeg(view, options.jpeg, &jpeg);
        if (s.ok()) {
          msg.set_jpeg(jpeg.bytes.data(), jpeg.bytes.size());
          msg.set_jpeg_downscale(static_cast<uint32_t>(options.jpeg.downscale));
        } else {
          Error(c, s);
        }
      }
      {
        std::lock_guard<std::mutex> lock(c.mu);
        msg.set_dropped_before(c.dropped_since_publish);
      }
      msg.set_publish_wall_ns(WallNanos());
      {
        std::lock_guard<std::mutex> lock(pub_mu);
        s = transport::Send(pub, c.config.id, msg);
      }
      {
        std::lock_guard<std::mutex> lock(c.mu);
        if (!s.ok()) {
          ++c.health.errors;
          c.health.last_error = s.ToString();
        } else {
          c.dropped_since_publish = 0;
          ++c.health.published;
          c.publish_times.push_back(MonotonicNanos());
        }
      }
      // The model follows slow lighting changes (it is used by this thread only,
      // see above). After publishing: the update only matters for the next
      // frame, and it is the costliest step of a view (a pass over every pixel),
      // so the view goes out about a millisecond sooner.
      if (options.background.adaptation_rate > 0) (void)c.model.Adapt(view, mask);
    }
    c.acquiring = false;
    c.device->Close();
  }

  CameraHealthSnapshot Snapshot(CameraState& c) {
    std::lock_guard<std::mutex> lock(c.mu);
    CameraHealthSnapshot h = c.health;
    h.id = c.config.id;
    const int64_t now = MonotonicNanos();
    while (!c.publish_times.empty() && now - c.publish_times.front() > 1000000000) c.publish_times.pop_front();
    h.fps = static_cast<double>(c.publish_times.size());
    const SyncCounters& k = Counters(c);
    h.lost = k.lost;
    h.mismatched = k.mismatched + k.duplicates;
    h.late = k.late;
    h.drops = h.lost + h.mismatched + h.late + h.failures + h.late_triggers + h.stale + h.skipped;
    h.background_age_s = c.model.empty() ? -1.0 : (WallNanos() - c.model_wall_ns) * 1e-9;
    return h;
  }

  // Commands from the control API (server/control.h): SUB on
  // endpoints.capture_control, topics "control.all" and "control.<camera id>".
  // learn_background relearns the named cameras (all when none is named) from
  // their next K frames; anything else is logged and ignored (the server
  // refuses exposure/gain itself). The server authenticated the request: the
  // token stays there, and this socket connects to the server only.
  void ControlLoop() {
    transport::SocketOptions so;
    so.subscriptions = {"control.all"};
    for (auto& c : cameras) so.subscriptions.push_back("control." + c->config.id);
    auto sub = transport::Connect(zmq::socket_type::sub, config.endpoints.capture_control, so);
    if (!sub.ok()) {
      log->warn("capture: control commands not received: {}", sub.status().ToString());
      return;
    }
    while (!stop.load()) {
      auto m = transport::ReceiveMessage<v1::ControlRequest>(sub.value(), std::chrono::milliseconds(100));
      if (!m.ok()) {
        if (m.status().code() != StatusCode::kDeadlineExceeded)
          log->warn("capture: control message dropped: {}", m.status().ToString());
        continue;
      }
      const v1::ControlRequest& r = m.value().message;
      if (!r.has_learn_background()) {
        log->warn("capture: control request {} ignored (only learn_background is handled here)", r.request_id());
        continue;
      }
      std::vector<std::string> ids(r.learn_background().camera_ids().begin(), r.learn_background().camera_ids().end());
      // Exact topic matching: ZeroMQ filters by prefix ("control.cam1" also
      // delivers "control.cam10"); learn_background always comes on .all.
      if (m.value().topic != "control.all") continue;
      log->info("capture: control request {}: learning the background of {} from the next {} frames",
                r.request_id(), ids.empty() ? std::string("every camera") : std::to_string(ids.size()) + " camera(s)",
                r.learn_background().frames() > 0 ? int(r.learn_background().frames()) : options.learn_frames);
      Learn(ids, static_cast<int>(r.learn_background().frames()));
    }
  }

  // The named cameras (all when empty) learn from their next K frames.
  void Learn(const std::vector<std::string>& ids, int frames) {
    for (auto& c : cameras) {
      if (!ids.empty() && std::find(ids.begin(), ids.end(), c->config.id) == ids.end()) continue;
      std::lock_guard<std::mutex> lock(c->mu);
      c->learning.clear();
      c->learn_remaining = std::max(2, frames > 0 ? frames : options.learn_frames);
    }
  }

  void HealthLoop() {
    int64_t last_log = 0;
    while (SleepFor(options.health_period_ms)) {
      v1::Health msg;
      msg.set_schema_version(1);
      msg.set_source("capture");
      msg.set_wall_ns(WallNanos());
      const bool log_now = MonotonicNanos() - last_log > 5000000000LL;
      for (auto& c : cameras) {
        const CameraHealthSnapshot h = Snapshot(*c);
        v1::CameraHealth* ch = msg.add_cameras();
        ch->set_id(h.id);
        ch->set_up(h.up);
        ch->set_fps(h.fps);
        ch->set_frames(h.published);
        ch->set_drops(h.drops);
        ch->set_last_error(h.last_error.empty() || hotplug_note.empty() || c->config.backend != "v4l2"
                               ? h.last_error
                               : h.last_error + "; " + hotplug_note);
        ch->set_background_age_s(h.background_age_s);
        ch->set_last_frame_wall_ns(h.last_frame_wall_ns);
        ch->set_exposure_us(options.camera.exposure_us);
        ch->set_gain_db(options.camera.gain_db);
        if (log_now) {
          log->info("{}: {} {:.1f} fps, {} published, {} dropped (lost {}, mismatched {}, late {}, failed {}, "
                    "triggers not sent {}, stale {}, skipped {}), bg age {:.0f} s{}",
                    h.id, h.up ? "up" : "DOWN", h.fps, h.published, h.drops, h.lost, h.mismatched, h.late, h.failures,
                    h.late_triggers + h.lockstep_skips, h.stale, h.skipped,
                    h.background_age_s, h.last_error.empty() ? "" : ", last error: " + h.last_error);
        }
      }
      if (log_now) last_log = MonotonicNanos();
      std::lock_guard<std::mutex> lock(health_mu);
      (void)transport::Send(health_pub, "health", msg);
    }
  }
};

CaptureDaemon::CaptureDaemon(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
CaptureDaemon::~CaptureDaemon() { Stop(); }

Result<std::unique_ptr<CaptureDaemon>> CaptureDaemon::Create(const StudioConfig& config, const std::string& host,
                                                             const CaptureOptions& options, CameraFactory factory) {
  HC_RETURN_IF_ERROR(options.Validate());
  auto impl = std::make_unique<Impl>();
  impl->config = config;
  impl->options = options;
  impl->factory = std::move(factory);
  for (size_t i = 0; i < config.cameras.size(); ++i) {
    const CameraConfig& cc = config.cameras[i];
    if (!host.empty() && cc.host != host) continue;
    auto c = std::make_unique<CameraState>();
    c->config = cc;
    c->index = static_cast<int>(i);
    c->health.id = cc.id;
    HC_ASSIGN_OR_RETURN(c->device, impl->factory(cc));
    SlotOptions slot;
    slot.period_ns = 1e9 / options.frame_rate;
    slot.tolerance = options.slot_tolerance;
    c->slotter = std::make_unique<TimestampSlotter>(slot);
    LedgerOptions lo;
    lo.period_ns = 1e9 / options.frame_rate;
    lo.late_ns = static_cast<int64_t>(options.late_ms) * 1000000;
    lo.exposure_tolerance = options.exposure_tolerance;
    HC_RETURN_IF_ERROR(lo.Validate());
    c->ledger = TriggerLedger(lo);
    ExposureSlotOptions eo;
    eo.period_ns = static_cast<double>(static_cast<int64_t>(1e9 / options.frame_rate));  // the tick period
    eo.tolerance = options.exposure_tolerance;
    eo.late_ns = lo.late_ns;
    HC_RETURN_IF_ERROR(eo.Validate());
    c->exposure = ExposureSlotter(eo);  // epoch set when the trigger clock starts
    const std::string path = options.background_dir + "/" + cc.id + ".hcbg";
    if (std::filesystem::exists(path)) {
      auto model = BackgroundModel::Load(path);
      if (model.ok()) {
        c->model = std::move(model).value();
        c->model_wall_ns = c->model.summary().learnt_wall_ns;
        Status s = c->model.SetOptions(options.background);
        if (!s.ok()) return s.WithContext(path);
      } else {
        impl->log->warn("{}: background {} not loaded: {}", cc.id, path, model.status().ToString());
        c->health.last_error = model.status().ToString();
      }
    }
    impl->cameras.push_back(std::move(c));
  }
  if (impl->cameras.empty()) {
    return InvalidArgumentError(config.source + ": no camera for host '" + host + "'");
  }
  transport::SocketOptions so;
  so.send_hwm = 100;
  HC_ASSIGN_OR_RETURN(impl->pub, transport::Bind(zmq::socket_type::pub, config.endpoints.capture_pub, so));
  impl->pub_endpoint = transport::LastEndpoint(impl->pub);
  HC_ASSIGN_OR_RETURN(impl->health_pub, transport::Bind(zmq::socket_type::pub, config.endpoints.health_pub, so));
  impl->health_endpoint = transport::LastEndpoint(impl->health_pub);
  return std::unique_ptr<CaptureDaemon>(new CaptureDaemon(std::move(impl)));
}

Status CaptureDaemon::Start() {
  Impl& d = *impl_;
  if (d.started) return FailedPreconditionError("capture daemon already started");
  d.started = true;
  for (auto& c : d.cameras) {
    CameraState* cs = c.get();
    // Named, so per-thread CPU (latency bench, top -H) tells the stages apart.
    cs->pipeline_thread = std::thread([&d, cs] {
      pthread_setname_np(pthread_self(), "cap-pipeline");
      d.PipelineLoop(*cs);
    });
    if (d.options.trigger == TriggerMode::kSoftware) {
      cs->trigger_thread = std::thread([&d, cs] {
        pthread_setname_np(pthread_self(), "cap-trigger");
        d.TriggerLoop(*cs);
      });
    }
  }
  if (d.options.trigger == TriggerMode::kSoftware) {
    d.clock_thread = std::thread([&d] {
      Deadline startup(std::chrono::milliseconds(d.options.startup_wait_ms));
      while (!startup.Expired() && !d.stop.load()) {
        bool all = true;
        for (auto& c : d.cameras) all = all && c->acquiring.load();
        if (all) break;
        d.SleepFor(10);
      }
      d.clock.Start(d.options.frame_rate, d.options.frame_id_origin);
      const int64_t epoch = d.clock.WallOf(0);
      for (auto& c : d.cameras) {
        std::lock_guard<std::mutex> lock(c->mu);
        c->exposure.SetEpoch(epoch);
      }
    });
  }
  bool usb = false;
  for (auto& c : d.cameras) usb = usb || c->config.backend == "v4l2";
  if (usb) {
    Status hs = d.hotplug.Start([&d](const UsbEvent& e) {
      if (!e.arrived) return;
      d.usb_arrivals.fetch_add(1);
      std::lock_guard<std::mutex> lock(d.sleep_mu);
      d.sleep_cv.notify_all();
    });
    if (!hs.ok()) {
      d.hotplug_note = hs.message();
      d.log->warn("capture: {}", hs.message());
    }
  }
  d.health_thread = std::thread([&d] { d.HealthLoop(); });
  if (!d.config.endpoints.capture_control.empty()) d.control_thread = std::thread([&d] { d.ControlLoop(); });
  d.log->info("capture: {} cameras, trigger {}, {} Hz, camera clock {}, publishing on {}", d.cameras.size(),
              TriggerModeName(d.options.trigger), d.options.frame_rate, CameraClockName(d.options.camera_clock),
              d.pub_endpoint);
  return Status::Ok();
}

void CaptureDaemon::Stop() {
  Impl& d = *impl_;
  if (!d.started) return;
  d.stop = true;
  {
    std::lock_guard<std::mutex> lock(d.sleep_mu);
    d.sleep_cv.notify_all();
  }
  d.clock.Wake();
  if (d.clock_thread.joinable()) d.clock_thread.join();
  for (auto& c : d.cameras) {
    if (c->trigger_thread.joinable()) c->trigger_thread.join();
    if (c->pipeline_thread.joinable()) c->pipeline_thread.join();
  }
  if (d.health_thread.joinable()) d.health_thread.join();
  if (d.control_thread.joinable()) d.control_thread.join();
  d.hotplug.Stop();
  d.started = false;
}

void CaptureDaemon::RequestLearn(const std::vector<std::string>& ids, int frames) { impl_->Learn(ids, frames); }

bool CaptureDaemon::AllBackgroundsReady() const {
  for (auto& c : impl_->cameras) {
    std::lock_guard<std::mutex> lock(c->mu);
    if (c->model.empty() || c->learn_remaining > 0) return false;
  }
  return true;
}

std::vector<CameraHealthSnapshot> CaptureDaemon::Health() const {
  std::vector<CameraHealthSnapshot> out;
  for (auto& c : impl_->cameras) out.push_back(impl_->Snapshot(*c));
  return out;
}

std::string CaptureDaemon::capture_endpoint() const { return impl_->pub_endpoint; }
std::string CaptureDaemon::health_endpoint() const { return impl_->health_endpoint; }

}  // namespace hullcast::capture
