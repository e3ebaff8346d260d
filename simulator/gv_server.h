// Hardware in the loop (issue 3, DESIGN.md §7): every simulated camera is served
// as a GigE Vision device on its own loopback address (127.0.0.2, .3, …;
// deploy/loopback-aliases adds them to `lo`), with a stable serial number
// ("HC-SIM-00"…). A receiver — the capture daemon, arv-viewer, arv-camera-test —
// reaches it through exactly the GVCP/GVSP code path of a real camera. The
// registers, GenICam XML and image fill are Aravis' ArvFakeCamera; the device on
// the wire is ours by default (ServeOptions::device "hullcast",
// simulator/gv_device.h: event-driven, a software trigger starts the exposure
// at once, no polling) or Aravis' ArvGvFakeCamera ("aravis", with the limits
// listed below).
//
// What a camera shows: the fake camera calls our fill-pattern callback for every
// frame it sends; the callback maps the trigger it answered to a scene frame
// index and copies that instant's rendered view into the buffer, converted to the
// PixelFormat the receiver chose (Mono8, Mono16, Bayer 8, RGB8) and cut to its
// region. Trigger index → scene frame: software trigger and free run count the
// camera's own frames (0, 1, 2, … over the whole serve); Line0 counts the pulses
// of the studio's sync generator, shared by all cameras (the real room's sync
// box), so every camera triggered by pulse p shows scene frame p. Each frame is
// logged in the TriggerRecord (in process, and as JSON Lines with
// ServeOptions::trigger_log), keyed by the GVSP frame id the receiver sees.
//
// Known limits of Aravis 0.8.26's fake camera and what we do about them:
//  - (device "aravis" only) It checks its trigger register on a fixed time grid
//    (1 / trigger frequency, 25 Hz by default) and busy-polls the last
//    sub-millisecond of each grid period; we raise the grid to
//    ServeOptions::trigger_poll_hz. The "hullcast" device reacts to the trigger
//    write itself and sleeps otherwise (gv_device.h).
//  - ("aravis") Its register holds only one pending software trigger: a
//    receiver must wait for frame n before it fires trigger n + 1 (a real camera
//    also ignores triggers while busy). "hullcast" answers each TriggerSoftware
//    command with one frame, also one that arrives while the previous frame is
//    being sent; a further one while that one waits is ignored (overtrigger).
//  - It has no trigger input line: with TriggerSource = Line0 it sends nothing.
//    Our sync generator emulates the line: on a pulse it briefly sets the device's
//    TriggerSource register to Software and fires TriggerSoftware; the fill
//    callback (on the device's own thread, which also serves GVCP) restores Line0.
//    A receiver reading TriggerSource during that window (the "hullcast" device
//    is woken at once, "aravis" takes up to one grid period) sees "Software".
//  - Inside the callback arv_buffer_get_data reports size 0 (the received size),
//    so the buffer's capacity is tracked from the payload at stream start.
//  - Frame ids start near 65400 and wrap 65535 → 1 (GVSP 16-bit block ids). A
//    receiver drops frames whose id goes backwards, so after a link outage the
//    new device continues the old id sequence (arv_buffer_set_frame_id in the
//    callback); after a power cycle ids restart, as on a rebooted camera.
//  - ("aravis" only) Until it has sent its first frame after AcquisitionStart the
//    device looks at its registers only every 100 ms, so the first trigger can
//    take that long.
//  - With 1400-byte packets (its default) whole 640×480 RGB8 frames missed
//    Aravis' frame retention on this loaded 2-core machine; the power-on packet
//    size is ServeOptions::packet_size (8192).
//  - ExposureTime and Gain registers are accepted but do not change the image
//    (the studio's own exposure and gain apply: SimOptions).
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/config.h"
#include "core/status.h"
#include "simulator/fault.h"
#include "simulator/gv_frame_source.h"
#include "simulator/gv_pixel.h"
#include "simulator/gv_trigger_record.h"

namespace hullcast::sim {

class Studio;

struct GvCameraSpec {
  std::string id;       // "cam00": the studio config's camera id
  std::string address;  // "127.0.0.2": an address some interface carries
  std::string serial;   // "HC-SIM-00": DeviceSerialNumber, stable over runs
  GvPixelFormat pixel_format = GvPixelFormat::kRGB8;  // power-on PixelFormat
};

// Options of the served room, from the studio config (FromConfig) or set directly.
struct ServeOptions {
  // Camera i (i < number of cameras of the frame source) uses cameras[i] when
  // given; otherwise address = first_address + i (last octet), serial =
  // serial_prefix + two digits, id = the frame source's camera id.
  std::vector<GvCameraSpec> cameras;
  std::string first_address = "127.0.0.2";
  std::string serial_prefix = "HC-SIM-";
  std::string pixel_format = "RGB8";  // power-on PixelFormat of generated cameras
  // Studio sync generator on Line0: pulses per second (0 = off). Default: the
  // studio frame rate.
  double line0_rate_hz = 25.0;
  // Who serves the registers on the wire: "hullcast" (simulator/gv_device.h,
  // event-driven: a trigger is answered at once, no polling; the default) or
  // "aravis" (ArvGvFakeCamera's device thread, which polls its trigger on a
  // time grid and busy-waits the last part of each grid period: 8 of them
  // cost the simulator most of a core). Both stamp exposures on this host's
  // wall clock (the room clock: capture camera_clock room), so a receiver's
  // frame ids hold whatever triggers a camera folds or misses. (The
  // "hullcast" device was once said to lose and mislabel frames: the daemon's
  // ids were then the camera's frame count, which a reopen or an ignored
  // trigger shifts, and receivers kept Aravis' one-payload socket buffer,
  // which a whole frame sent at once overflows when the receiving thread
  // waits for a core: capture/aravis_camera.cc now asks for four payloads.)
  std::string device = "hullcast";
  // "aravis" device only: how often it looks at its trigger register; the
  // latency of a software trigger is at most 1 / trigger_poll_hz (fake camera
  // default 25 Hz), and each look busy-polls up to 1 ms.
  double trigger_poll_hz = 200.0;
  // Power-on GevSCPSPacketSize (bytes per GVSP packet, headers included); the
  // receiver may change it. Jumbo-frame size, as GigE Vision rooms run: loopback's
  // MTU is 64 KiB, and a frame in fewer packets costs both sides fewer system
  // calls (Aravis' fake camera defaults to 1400).
  int packet_size = 8192;
  int64_t first_frame = 0;  // scene frame of trigger index 0
  // Software trigger: what a frame's trigger index (and so the scene it shows)
  // is. 0: the camera's own frame count (0, 1, 2, … over the serve) — right
  // for a client that waits for frame k before it fires trigger k + 1. > 0
  // (FromConfig: the studio frame rate, which is the capture daemon's trigger
  // rate): the room instant of the exposure on the wall-clock grid of this
  // rate, floor(t · rate + 2 ms · rate) (TriggerEntry::room_instant; the
  // capture daemon's ticks lie on the same grid), counted from the instant of
  // the serve's first software trigger; t is when the command arrived
  // ("hullcast" device) or when the frame was filled ("aravis", up to one
  // trigger poll and any starvation later), and is also the frame's GVSP
  // timestamp. A camera that missed or folded a trigger, or got none for a while,
  // then still shows — and is recorded under — the instant it was triggered
  // at, as a real camera would.
  double trigger_clock_hz = 0.0;
  // Render the next frame of each camera in the background while the receiver
  // works on the current one, so the device's thread (which also answers GVCP)
  // only converts and copies.
  bool prefetch = true;
  // Render threads (0: one per core of this host, at most one per camera);
  // each renders whole views on its own.
  int prefetch_threads = 0;
  // Instants rendered ahead from each prefetch request (the next trigger's and
  // the ones after it), so that a view is usually ready before its trigger.
  int prefetch_ahead = 3;
  // Nice value of the render threads (0..19). 0 by default: measured in the
  // latency bench's room on this 2-core host, nice 10 starved them behind
  // the room's other processes, so the views were not ready at their trigger
  // and the device threads rendered them (1659 of 2143) on the latency path.
  // The renders are work the room must do anyway; a lower priority only
  // moves it later. For hosts with spare cores.
  int prefetch_nice = 0;
  // Scene frames (from first_frame on) whose views are all rendered before
  // the cameras come up and kept for the serve (0 = none; memory: frames ×
  // cameras × width × height × 3 bytes). For measuring the room rather than
  // the simulator: real cameras expose on their own hardware, while these
  // render on the host's cores. Later frames are rendered as the serve goes.
  int prerender_frames = 0;
  FaultOptions faults;
  // Studio config written once the cameras are up (cameras[] = the served
  // devices, backend aravis); "" = none. It starts from base_config_yaml (the
  // embedded default room when empty), every other key kept.
  std::string config_out;
  std::string base_config_yaml;
  std::string trigger_log;  // JSON Lines trigger record; "" = in process only

  // `num_cameras` < 0 skips the checks that need the camera count.
  Status Validate(int num_cameras = -1) const;
  // `cameras[]` entries with backend aravis become `cameras` (address, serial,
  // id, pixel_format); `sim.serve` (keys = the scalar fields above) and
  // `sim.faults` (fault.h) override the defaults; line0_rate_hz defaults to
  // config.frame_rate.
  static Result<ServeOptions> FromConfig(const StudioConfig& config);
};

struct ServeReport {
  std::vector<GvCameraSpec> cameras;       // as served
  std::string config_path;                 // written studio config ("" = none)
  std::vector<uint64_t> frames;            // per camera, frames filled (dropped included)
  std::vector<uint64_t> dropped;           // per camera, frames lost by the drop fault
  std::vector<uint64_t> render_failures;   // per camera
  std::vector<uint64_t> line0_overruns;    // pulses a camera was still busy for
  int64_t line0_pulses = 0;
  int outages = 0;                         // outages that happened (scheduled or TakeDown)
  double seconds = 0;                      // time served
  std::string ToString() const;            // one line per camera, for the CLI
};

// Fails with a clear message (naming deploy/loopback-aliases) when an address is
// not carried by any interface: the fake camera could not bind to it.
Status CheckInterfaceAddresses(const std::vector<std::string>& addresses);

// The studio config text with `cameras[]` replaced by the served cameras.
Result<std::string> ServedStudioYaml(const std::string& base_yaml, const std::vector<GvCameraSpec>& cameras);

class GvServer {
 public:
  // Creates and starts every camera and the sync/fault thread. `source` must
  // outlive the server.
  static Result<std::unique_ptr<GvServer>> Start(const GvFrameSource& source, const ServeOptions& options);
  ~GvServer();  // Stop()

  int num_cameras() const;
  const std::vector<GvCameraSpec>& cameras() const;
  TriggerRecord& record();
  const TriggerRecord& record() const;
  const FaultPlan& fault_plan() const;

  // The camera stops answering (its device and sockets go away) until BringUp.
  // Scheduled outages (faults.outages) call these on their own.
  Status TakeDown(int camera, OutageMode mode);
  Status BringUp(int camera);
  bool IsUp(int camera) const;

  int64_t line0_pulses() const;
  ServeReport Report() const;
  void Stop();

  struct Impl;

 private:
  explicit GvServer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// What `hullcast sim --serve` runs: serves every camera of `studio` until *stop
// becomes true (or, with max_frames > 0, until every camera produced that many
// frames), then fills *report. Writes options.config_out once the cameras are up.
Status ServeCameras(const Studio& studio, const ServeOptions& options, std::atomic<bool>* stop,
                    ServeReport* report, int64_t max_frames = 0);

}  // namespace hullcast::sim
