// The capture daemon (issue 5, DESIGN.md §1): one per camera host. Per camera a
// trigger thread (software trigger at the room rate, on a tick shared by all
// cameras) and a pipeline thread: grab → frame id (capture/sync.h) → background
// subtraction → cleanup → contours → JPEG → SilhouetteFrame, published on
// capture_pub with topic = camera id. Health (fps, drops, last error, background
// age, up/down) goes out on health_pub and to the log. A camera that stops
// answering is marked down after `down_after_ms` without a frame, reopened with
// backoff, and never holds back the others: each camera has its own threads, and
// a GVCP call blocked in retries only blocks its own camera's threads.
// Control: a SUB on endpoints.capture_control takes learn_background requests
// forwarded by the control API (server/control.h, topic "control.all").
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "capture/background_model.h"
#include "capture/camera_device.h"
#include "capture/jpeg.h"
#include "capture/silhouette.h"
#include "core/config.h"
#include "core/status.h"

namespace hullcast::capture {

enum class FrameIdOrigin {
  kStart,  // room id 0 = the daemon's first trigger (one capture host)
  kWall,   // room id = wall-clock slot, epoch 0: hosts under NTP/PTP agree
};

// What the cameras' timestamps are (capture.camera_clock).
enum class CameraClock {
  // Each camera its own clock (no PTP, or PTP in another time base): software
  // trigger ids from the cross-checked trigger ledger (capture/sync.h
  // TriggerLedger); Line0 / free run slots from the host's arrival time.
  kOwn,
  // The room's clock: GigE Vision 2.0 cameras synchronised by PTP (IEEE 1588)
  // to a grandmaster on the hosts' wall-clock time base, or the simulated
  // cameras (they stamp this host's wall clock). The id is the exposure's room
  // instant (capture/sync.h ExposureSlotter), which folded or missed triggers
  // cannot shift; Line0 / free run slots from the exposure stamp too.
  kRoom,
};
const char* CameraClockName(CameraClock clock);

// The `capture:` section of the studio config (keys = field names; nested
// `camera`, `background`, `silhouette`, `jpeg` maps).
struct CaptureOptions {
  TriggerMode trigger = TriggerMode::kSoftware;
  double frame_rate = 25.0;             // trigger rate / slot rate (default: studio frame_rate)
  FrameIdOrigin frame_id_origin = FrameIdOrigin::kStart;
  double slot_tolerance = 0.25;         // Line0 / free run: fraction of a period
  // `camera_clock: own | room`; FromConfig's default is room for a config with
  // a sim: section (the simulated cameras), own otherwise.
  CameraClock camera_clock = CameraClock::kOwn;
  // Software trigger: a view exposed more than this fraction of a period after
  // its trigger's instant shows another moment than the other cameras' views
  // of the id (its trigger thread or the camera ran late) and is dropped as
  // late; a trigger thread that wakes this late does not send.
  double exposure_tolerance = 0.35;
  CameraSettings camera;                // per camera, pixel_format from cameras[]
  BackgroundOptions background;
  SilhouetteOptions silhouette;
  JpegOptions jpeg;
  bool send_jpeg = true;
  std::string background_dir = "backgrounds";  // <dir>/<camera id>.hcbg
  int learn_frames = 30;                // K frames of the empty stage
  int down_after_ms = 500;              // no frame for this long → camera down (unhealthy)
  int reopen_after_ms = 1500;           // down this long → close and reopen
  int reopen_backoff_ms = 250;          // first retry delay, doubled up to the max
  int reopen_backoff_max_ms = 4000;
  int health_period_ms = 250;
  int grab_timeout_ms = 100;
  int late_ms = 1000;                   // a frame arriving later than this after its trigger is dropped,
                                        // and a trigger unanswered this long is lost
  // Software trigger: the first trigger waits (up to this long) until every
  // camera is acquiring, so all cameras answer the same first trigger and their
  // frame counts agree from the start; a camera that opens later joins at the
  // current trigger.
  int startup_wait_ms = 10000;

  Status Validate() const;
  static Result<CaptureOptions> FromConfig(const StudioConfig& config);
};

struct CameraHealthSnapshot {
  std::string id;
  bool up = false;
  bool open = false;
  double fps = 0;
  uint64_t published = 0;
  uint64_t drops = 0;           // lost + mismatched + late + failed frames
  uint64_t lost = 0, mismatched = 0, late = 0;
  uint64_t failures = 0;        // incomplete / corrupt / unconvertible frames
  uint64_t errors = 0;          // open / configure / processing errors
  uint64_t reopens = 0;
  uint64_t triggers = 0;
  uint64_t late_triggers = 0;   // software triggers not sent: this thread was too late for their tick
  uint64_t lockstep_skips = 0;  // ticks not sent while the frame ids were being anchored (one in flight)
  uint64_t stale = 0;           // frames dropped older than late_ms before processing (a backlog)
  uint64_t skipped = 0;         // frames passed over in the receive queue to take the newest
  double background_age_s = -1; // < 0: no model
  std::string last_error;
  int64_t last_frame_wall_ns = 0;
  int64_t down_since_wall_ns = 0;
};

using CameraFactory = std::function<Result<std::unique_ptr<CameraDevice>>(const CameraConfig&)>;
// aravis and v4l2 backends.
Result<std::unique_ptr<CameraDevice>> MakeCamera(const CameraConfig& camera);

class CaptureDaemon {
 public:
  // Cameras of `host` (all when empty). Binds capture_pub and health_pub.
  static Result<std::unique_ptr<CaptureDaemon>> Create(const StudioConfig& config, const std::string& host,
                                                       const CaptureOptions& options,
                                                       CameraFactory factory = MakeCamera);
  ~CaptureDaemon();

  Status Start();
  void Stop();
  // Learn every camera's (or the named ones') background from its next K frames
  // (0 = options.learn_frames); saved to background_dir when done.
  void RequestLearn(const std::vector<std::string>& camera_ids, int frames);
  // True once every camera has a background model.
  bool AllBackgroundsReady() const;

  std::vector<CameraHealthSnapshot> Health() const;
  std::string capture_endpoint() const;  // as bound (resolves "*" ports)
  std::string health_endpoint() const;

  struct Impl;

 private:
  explicit CaptureDaemon(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace hullcast::capture
