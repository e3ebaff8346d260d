#include "simulator/gv_server.h"

#include <pthread.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <arpa/inet.h>
#include <ifaddrs.h>
#include <netinet/in.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstring>
#include <fstream>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

#include <arv.h>
#include <tbb/global_control.h>

#include "core/clock.h"
#include "core/log.h"
#include "simulator/gv_device.h"

namespace hullcast::sim {
namespace {

// Registers of Aravis' fake camera for TriggerSelector = FrameStart (index 0),
// the only selector its streaming thread looks at (arvfakecamera.h).
constexpr guint32 kRegTriggerMode = ARV_FAKE_CAMERA_REGISTER_TRIGGER_MODE;
constexpr guint32 kRegTriggerSource = ARV_FAKE_CAMERA_REGISTER_TRIGGER_SOURCE;
constexpr guint32 kRegTriggerSoftware = ARV_FAKE_CAMERA_REGISTER_TRIGGER_SOFTWARE;
constexpr guint32 kRegAcquisition = ARV_FAKE_CAMERA_REGISTER_ACQUISITION;
// GigE Vision bootstrap register SCPS0 (stream channel 0 packet size), low 16 bits.
constexpr guint32 kRegStreamChannel0PacketSize = 0x0d04;
constexpr guint32 kTriggerSourceLine0 = 0;     // enum values of its GenICam XML
constexpr guint32 kTriggerSourceSoftware = 1;
constexpr size_t kSerialMax = 16;  // ARV_GVBS_SERIAL_NUMBER_SIZE, terminator included

std::shared_ptr<spdlog::logger> L() { return Log("sim"); }

// GVSP 16-bit block ids skip 0 (reserved), as the fake camera does: 65535 → 1.
uint64_t NextGvspId(uint64_t id) { return id >= 65535 ? 1 : id + 1; }

guint32 ReadReg(ArvFakeCamera* fake, guint32 address) {
  guint32 v = 0;
  arv_fake_camera_read_register(fake, address, &v);
  return v;
}

Result<in_addr> ParseIpv4(const std::string& text, const std::string& what) {
  in_addr a{};
  if (inet_pton(AF_INET, text.c_str(), &a) != 1) return InvalidArgumentError(what + ": '" + text + "' is not an IPv4 address");
  return a;
}

std::string Ipv4String(in_addr a) {
  char buf[INET_ADDRSTRLEN];
  inet_ntop(AF_INET, &a, buf, sizeof(buf));
  return buf;
}

// The rendered views of the room, shared by every camera's device thread.
// Each (scene frame, camera) is rendered once: by the prefetch thread, which
// renders the next instant's views of every camera while the receivers handle
// this one, or by the device thread that needs a view nobody has started (it
// waits for one being rendered). Per-camera prefetching guessed each camera's
// next frame on its own: a camera that had ignored a trigger (busy on a
// loaded host) asked for another frame than the guess and rendered it on its
// device thread, beside the wasted prefetch — more load, more ignored
// triggers. Here every camera triggered at instant n shares n's render, so
// only instants no camera takes are rendered in vain.
class ViewCache {
 public:
  // `threads` render threads (0: one per core, at most one per camera), each
  // rendering whole views on its own (no nested parallel loop): on a 2-core
  // host, one render thread per camera (8) only multiplied the runnable
  // threads that the device threads, which answer GVCP and send the frames,
  // queue behind. `ahead`: instants rendered from each request on (the
  // requested one and the ones after it), so a view is usually ready one or
  // more periods before its trigger and a fill only converts and copies.
  //
  // `nice`: the render threads' nice value (Linux: per thread; see
  // ServeOptions::prefetch_nice). A view a fill needs before a render thread
  // got to it is rendered by the device thread.
  //
  // `prerender_count` > 0: the views of scene frames [prerender_first,
  // prerender_first + prerender_count) are all rendered here, before any
  // camera is served, and kept for the whole serve (ServeOptions::
  // prerender_frames): the cameras then play a rendered take, as a camera
  // stand-in that reads frames from disk would, and the renderer's CPU leaves
  // the host while the room runs. Later frames are rendered as above.
  ViewCache(const GvFrameSource& source, bool prefetch, int threads, int ahead, int nice, int64_t prerender_first,
            int prerender_count)
      : source_(source), prefetch_(prefetch), ahead_(std::max(1, ahead)), pinned_first_(prerender_first) {
    if (threads <= 0) threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    threads = std::min(threads, std::max(1, source_.num_cameras()));
    if (prerender_count > 0) Prerender(prerender_count, threads);
    for (int i = 0; prefetch_ && i < threads; ++i) {
      threads_.emplace_back([this, nice] {
        pthread_setname_np(pthread_self(), "sim-prefetch");
        if (nice != 0 && setpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)), nice) != 0) {
          L()->debug("render thread: setpriority({}) failed: {}", nice, std::strerror(errno));
        }
        Loop();
      });
    }
  }
  ~ViewCache() {
    {
      std::lock_guard<std::mutex> lock(mu_);
      stop_ = true;
    }
    cv_.notify_all();
    for (auto& t : threads_) t.join();
  }

  // The image of `frame` for `camera` (shared, read-only pixels): rendered,
  // being rendered (waits for it), or rendered now by the caller.
  Status Get(int64_t frame, int camera, cv::Mat* rgb) {
    const auto c = static_cast<size_t>(camera);
    if (const cv::Mat* pinned = Pinned(frame, camera)) {  // read-only after construction: no lock
      pinned_hits_.fetch_add(1, std::memory_order_relaxed);
      *rgb = *pinned;
      return Status::Ok();
    }
    std::unique_lock<std::mutex> lock(mu_);
    bool waited = false;
    while (!stop_) {
      View& v = EntryOf(frame).views[c];
      if (v.state == kReady) {
        hits_ += waited ? 0 : 1;
        *rgb = v.rgb;
        return v.status;
      }
      if (v.state == kNone) break;  // nobody renders it (or it was evicted meanwhile): this thread does
      waits_ += waited ? 0 : 1;
      waited = true;
      cv_.wait(lock, [&] { return stop_ || EntryOf(frame).views[c].state != kRendering; });
    }
    if (stop_) return UnavailableError("view cache stopped");
    EntryOf(frame).views[c].state = kRendering;
    ++rendered_by_caller_;
    lock.unlock();
    cv::Mat out;
    Status s = source_.RenderRgb(frame, camera, &out);
    lock.lock();
    View& v = EntryOf(frame).views[c];  // the map may have changed meanwhile
    v.rgb = out;
    v.status = s;
    v.state = kReady;
    cv_.notify_all();
    *rgb = out;
    return s;
  }

  // Renders every camera's view of `frame` and of the `ahead - 1` frames after
  // it ahead of time (the newest request wins).
  void Request(int64_t frame) {
    if (!prefetch_) return;
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (frame <= requested_) return;
      requested_ = frame;
    }
    cv_.notify_all();
  }

  uint64_t hits() {
    std::lock_guard<std::mutex> lock(mu_);
    return hits_;
  }
  // Views a fill found ready / had to wait for / had to render itself.
  std::string Summary() {
    std::lock_guard<std::mutex> lock(mu_);
    return std::to_string(pinned_hits_.load()) + " pre-rendered, " + std::to_string(hits_) + " ready, " +
           std::to_string(waits_) + " waited for, " + std::to_string(rendered_by_caller_) +
           " rendered by the device thread";
  }

 private:
  enum State { kNone, kRendering, kReady };
  struct View {
    State state = kNone;
    cv::Mat rgb;
    Status status;
  };
  struct Entry {
    std::vector<View> views;
  };
  // Frames kept: a slow camera may still want a recent one, and the frames
  // rendered ahead must not evict the ones being served.
  static constexpr size_t kKeptBehind = 4;
  size_t kept() const { return kKeptBehind + static_cast<size_t>(ahead_); }

  Entry& EntryOf(int64_t frame) {
    auto it = cache_.find(frame);
    if (it == cache_.end()) {
      it = cache_.emplace(frame, Entry{std::vector<View>(static_cast<size_t>(source_.num_cameras()))}).first;
      // Evict the oldest finished frames beyond kept() (never one being rendered).
      while (cache_.size() > kept()) {
        auto oldest = cache_.begin();
        if (oldest->first == frame) break;
        bool busy = false;
        for (const View& v : oldest->second.views) busy = busy || v.state == kRendering;
        if (busy) break;
        cache_.erase(oldest);
      }
    }
    return it->second;
  }

  void Loop() {
    std::unique_lock<std::mutex> lock(mu_);
    while (true) {
      int camera = -1;
      int64_t frame = -1;
      cv_.wait(lock, [&] {
        if (stop_) return true;
        if (requested_ < 0) return false;
        // The earliest instant first: it is the one a trigger comes for next.
        for (int64_t f = requested_; f < requested_ + ahead_; ++f) {
          if (Pinned(f, 0) != nullptr) continue;  // pre-rendered
          Entry& e = EntryOf(f);
          for (size_t c = 0; c < e.views.size(); ++c) {
            if (e.views[c].state == kNone) {
              camera = static_cast<int>(c);
              frame = f;
              return true;
            }
          }
        }
        return false;
      });
      if (stop_) return;
      EntryOf(frame).views[static_cast<size_t>(camera)].state = kRendering;
      lock.unlock();
      cv::Mat out;
      Status s = source_.RenderRgb(frame, camera, &out);
      lock.lock();
      View& v = EntryOf(frame).views[static_cast<size_t>(camera)];
      v.rgb = out;
      v.status = s;
      v.state = kReady;
      cv_.notify_all();
    }
  }

  // The pre-rendered view of (frame, camera), or null. A view whose render
  // failed is not kept: Get() renders it again and reports its status.
  const cv::Mat* Pinned(int64_t frame, int camera) const {
    const int64_t cams = source_.num_cameras();
    const int64_t i = (frame - pinned_first_) * cams + camera;
    if (frame < pinned_first_ || i < 0 || i >= static_cast<int64_t>(pinned_.size())) return nullptr;
    const cv::Mat& m = pinned_[static_cast<size_t>(i)];
    return m.empty() ? nullptr : &m;
  }

  void Prerender(int count, int threads) {
    const int cams = source_.num_cameras();
    const int64_t total = static_cast<int64_t>(count) * cams;
    pinned_.assign(static_cast<size_t>(total), cv::Mat());
    Stopwatch watch;
    std::atomic<int64_t> next{0};
    std::atomic<int64_t> failed{0};
    std::vector<std::thread> pool;
    for (int t = 0; t < threads; ++t) {
      pool.emplace_back([&] {
        for (int64_t i = next++; i < total; i = next++) {
          cv::Mat out;
          if (source_.RenderRgb(pinned_first_ + i / cams, static_cast<int>(i % cams), &out).ok()) {
            pinned_[static_cast<size_t>(i)] = out;
          } else {
            ++failed;
          }
        }
      });
    }
    for (auto& t : pool) t.join();
    size_t bytes = 0;
    for (const cv::Mat& m : pinned_) bytes += m.total() * m.elemSize();
    L()->info("pre-rendered {} frames x {} cameras in {:.1f} s on {} threads ({} MB kept, {} renders failed)", count,
              cams, watch.ElapsedMs() * 1e-3, threads, bytes >> 20, failed.load());
  }

  // The render threads above are the serve's parallelism: the renderer's
  // oneTBB loops (RenderView's rows) run inline on each of them, not on
  // oneTBB workers that would multiply the runnable threads again. Process-
  // wide while the serve lives; the renderer's own Embree device no longer
  // imposes it on every process that renders (simulator/render.cc).
  tbb::global_control one_tbb_thread_{tbb::global_control::max_allowed_parallelism, 1};
  const GvFrameSource& source_;
  const bool prefetch_;
  const int ahead_;
  const int64_t pinned_first_;
  std::vector<cv::Mat> pinned_;  // (frame - pinned_first_) * cameras + camera; fixed after construction
  std::atomic<uint64_t> pinned_hits_{0};
  std::mutex mu_;
  std::condition_variable cv_;
  bool stop_ = false;
  int64_t requested_ = -1;
  std::map<int64_t, Entry> cache_;
  uint64_t hits_ = 0, waits_ = 0, rendered_by_caller_ = 0;
  std::vector<std::thread> threads_;
};

class CameraServer;

// What the fill callback of one device (one ArvGvFakeCamera lifetime) needs.
struct DeviceContext {
  CameraServer* server = nullptr;
  // Exactly one of these serves the registers of `fake` on the wire.
  std::unique_ptr<GvDevice> device;  // ServeOptions::device "hullcast" (event-driven)
  ArvGvFakeCamera* gv = nullptr;     // "aravis": Aravis' own device thread
  ArvFakeCamera* fake = nullptr;
  int generation = 0;
  bool dropping = false;        // gvsp-lost-ratio currently 1
  // Link outage: the device did not reboot, so its GVSP block ids go on where they
  // were (a receiver drops frames whose id goes backwards as late packets).
  bool continue_ids = false;
  uint64_t next_id = 0;
  ArvBuffer* buffer = nullptr;  // the streaming thread's image buffer, while alive
  size_t capacity = 0;          // its allocated size (payload at stream start)
};

void FillThunk(ArvBuffer* buffer, void* data, guint32 exposure_us, guint32 gain, ArvPixelFormat format);

void OnBufferFinalized(gpointer data, GObject*) {
  auto* ctx = static_cast<DeviceContext*>(data);
  ctx->buffer = nullptr;
  ctx->capacity = 0;
}

// The studio's clock for software triggers (ServeOptions::trigger_clock_hz).
// The room fires trigger n at wall time n / rate (the capture daemon's ticks:
// the wall clock is what the room's hosts and PTP cameras share), and a camera
// exposes when its trigger reaches it, so an exposure at wall time t belongs
// to room instant floor((t + early) · rate) — early allows for a clock error
// of a couple of milliseconds, as the daemon's exposure slots do
// (capture/sync.h ExposureSlotter; the two cannot share code, so the rule is
// written twice). The scene shown is that instant's, counted from the instant
// of the serve's first software trigger. A camera that missed or folded a
// trigger, or got none for a while, still shows — and is recorded under — the
// instant it was exposed at, as a real camera would.
class TriggerClock {
 public:
  static constexpr int64_t kEarlyNs = 2'000'000;
  explicit TriggerClock(double rate_hz)
      : rate_hz_(rate_hz), period_ns_(rate_hz > 0 ? static_cast<int64_t>(1e9 / rate_hz) : 0) {}
  bool enabled() const { return period_ns_ > 0; }
  // Room instant of an exposure at wall time `wall_ns`.
  int64_t InstantOf(int64_t wall_ns) const { return (wall_ns + kEarlyNs) / period_ns_; }
  // Scene index of an exposure at `wall_ns` (the first call starts the clock).
  int64_t IndexOf(int64_t wall_ns) {
    std::lock_guard<std::mutex> lock(mu_);
    if (!started_) {
      started_ = true;
      first_instant_ = InstantOf(wall_ns);
    }
    return std::max<int64_t>(0, InstantOf(wall_ns) - first_instant_);
  }
  // The same without starting the clock (0 until it has started).
  int64_t Peek(int64_t wall_ns) {
    std::lock_guard<std::mutex> lock(mu_);
    if (!started_) return 0;
    return std::max<int64_t>(0, InstantOf(wall_ns) - first_instant_);
  }
  double rate_hz() const { return rate_hz_; }

 private:
  const double rate_hz_;
  const int64_t period_ns_;
  std::mutex mu_;
  bool started_ = false;
  int64_t first_instant_ = 0;
};

struct Shared {
  const GvFrameSource* source = nullptr;
  const ServeOptions* options = nullptr;
  FaultPlan plan;
  TriggerRecord* record = nullptr;
  TriggerClock* trigger_clock = nullptr;
  ViewCache* views = nullptr;
};

class CameraServer {
 public:
  CameraServer(int index, GvCameraSpec spec, const Shared& shared)
      : index_(index), spec_(std::move(spec)), shared_(shared),
        views_(*shared.views) {}
  ~CameraServer() { Destroy(nullptr); }

  const GvCameraSpec& spec() const { return spec_; }

  // Creates the device; `restore` = register memory to start from (link outage).
  Status Create(const std::vector<uint8_t>* restore) {
    std::lock_guard<std::mutex> lock(device_mu_);
    if (ctx_ != nullptr) return Status::Ok();
    const std::string bind_hint = " (another process serving it, or the address is not on an interface: "
                                  "run deploy/loopback-aliases as root)";
    auto ctx = std::make_unique<DeviceContext>();
    ctx->server = this;
    if (shared_.options->device == "aravis") {
      ArvGvFakeCamera* gv = arv_gv_fake_camera_new_full(spec_.address.c_str(), spec_.serial.c_str(), nullptr);
      if (gv == nullptr) return InternalError(spec_.id + ": arv_gv_fake_camera_new_full failed");
      if (!arv_gv_fake_camera_is_running(gv)) {
        g_object_unref(gv);
        return UnavailableError(spec_.id + ": the GigE Vision fake camera could not bind to " + spec_.address +
                                bind_hint);
      }
      ctx->gv = gv;
      ctx->fake = arv_gv_fake_camera_get_fake_camera(gv);
    } else {
      auto device = GvDevice::Start(spec_.address, spec_.serial);
      if (!device.ok()) {
        return UnavailableError(spec_.id + ": the GigE Vision device could not start on " + spec_.address + ": " +
                                device.status().message() + bind_hint);
      }
      ctx->device = std::move(device).value();
      ctx->fake = ctx->device->fake();
    }
    ctx->generation = generation_;
    if (restore != nullptr && last_frame_id_.load() != 0) {
      ctx->continue_ids = true;
      ctx->next_id = NextGvspId(last_frame_id_.load());
    }
    // Callback first: with restored registers the device may stream at once.
    arv_fake_camera_set_fill_pattern(ctx->fake, &FillThunk, ctx.get());
    if (ctx->gv != nullptr) arv_fake_camera_set_trigger_frequency(ctx->fake, shared_.options->trigger_poll_hz);
    if (restore != nullptr) {
      arv_fake_camera_write_memory(ctx->fake, 0, static_cast<guint32>(restore->size()), restore->data());
    } else {
      // Power-on defaults of this camera's "firmware": the sensor is the render.
      const cv::Size size = shared_.source->image_size(index_);
      arv_fake_camera_write_register(ctx->fake, ARV_FAKE_CAMERA_REGISTER_SENSOR_WIDTH, size.width);
      arv_fake_camera_write_register(ctx->fake, ARV_FAKE_CAMERA_REGISTER_SENSOR_HEIGHT, size.height);
      arv_fake_camera_write_register(ctx->fake, ARV_FAKE_CAMERA_REGISTER_WIDTH, size.width);
      arv_fake_camera_write_register(ctx->fake, ARV_FAKE_CAMERA_REGISTER_HEIGHT, size.height);
      arv_fake_camera_write_register(ctx->fake, ARV_FAKE_CAMERA_REGISTER_PIXEL_FORMAT,
                                     static_cast<guint32>(spec_.pixel_format));
      arv_fake_camera_write_register(ctx->fake, kRegStreamChannel0PacketSize,
                                     static_cast<guint32>(shared_.options->packet_size));
    }
    ctx_ = std::move(ctx);
    return Status::Ok();
  }

  // Destroys the device (sockets closed, thread joined). With `snapshot`, first
  // copies its register memory there.
  void Destroy(std::vector<uint8_t>* snapshot) {
    std::unique_ptr<DeviceContext> ctx;
    {
      std::lock_guard<std::mutex> lock(device_mu_);
      if (ctx_ == nullptr) return;
      ctx = std::move(ctx_);
      if (snapshot != nullptr) {
        snapshot->assign(ARV_FAKE_CAMERA_MEMORY_SIZE, 0);
        arv_fake_camera_read_memory(ctx->fake, 0, ARV_FAKE_CAMERA_MEMORY_SIZE, snapshot->data());
      }
      // Joins the device thread (which may be inside Fill; Fill never takes device_mu_).
      if (ctx->gv != nullptr) g_object_unref(ctx->gv);
      ctx->device.reset();
    }
    std::lock_guard<std::mutex> lock(line0_mu_);
    if (pending_pulse_ >= 0 && snapshot != nullptr) {
      // An armed Line0 emulation must not survive in the saved registers.
      const guint32 line0 = GUINT32_TO_BE(kTriggerSourceLine0), zero = 0;
      std::memcpy(snapshot->data() + kRegTriggerSource, &line0, 4);
      std::memcpy(snapshot->data() + kRegTriggerSoftware, &zero, 4);
    }
    pending_pulse_ = -1;
    ++generation_;
  }

  bool IsUp() const {
    std::lock_guard<std::mutex> lock(device_mu_);
    return ctx_ != nullptr;
  }

  Status TakeDown(OutageMode mode) {
    if (!IsUp()) return FailedPreconditionError(spec_.id + " is already down");
    Destroy(mode == OutageMode::kLink ? &snapshot_ : nullptr);
    if (mode == OutageMode::kPowerCycle) snapshot_.clear();
    outages_.fetch_add(1);
    L()->info("{} ({}) stops answering ({})", spec_.id, spec_.address, OutageModeName(mode));
    return Status::Ok();
  }

  Status BringUp() {
    if (IsUp()) return Status::Ok();
    Status s = Create(snapshot_.empty() ? nullptr : &snapshot_);
    snapshot_.clear();
    if (s.ok()) L()->info("{} ({}) answers again", spec_.id, spec_.address);
    return s;
  }

  // A pulse of the studio's sync generator on Line0 (see gv_server.h).
  void Pulse(int64_t pulse) {
    std::lock_guard<std::mutex> lock(device_mu_);
    if (ctx_ == nullptr) return;
    ArvFakeCamera* fake = ctx_->fake;
    std::lock_guard<std::mutex> lock0(line0_mu_);
    if (pending_pulse_ >= 0) {
      // Still armed: the device has not taken the previous pulse (not on its
      // trigger grid yet, or stopped meanwhile). Like a busy sensor, drop this one.
      if (ReadReg(fake, kRegAcquisition) == 0) {
        arv_fake_camera_write_register(fake, kRegTriggerSoftware, 0);
        arv_fake_camera_write_register(fake, kRegTriggerSource, kTriggerSourceLine0);
        pending_pulse_ = -1;
      } else {
        line0_overruns_.fetch_add(1);
      }
      return;
    }
    if (ReadReg(fake, kRegTriggerMode) != 1 || ReadReg(fake, kRegTriggerSource) != kTriggerSourceLine0 ||
        ReadReg(fake, kRegAcquisition) == 0 || arv_fake_camera_get_control_channel_privilege(fake) == 0) {
      return;
    }
    pending_pulse_ = pulse;
    arv_fake_camera_write_register(fake, kRegTriggerSource, kTriggerSourceSoftware);
    arv_fake_camera_write_register(fake, kRegTriggerSoftware, 1);
    if (ctx_->device) ctx_->device->Wake();  // exposure now, not at the next grid point
  }

  // On the device's thread, for every frame it sends.
  void Fill(DeviceContext* ctx, ArvBuffer* buffer, ArvPixelFormat format) {
    TriggerEntry e;
    int64_t trigger_ns = 0;  // software trigger: when its command arrived (0 = unknown)
    e.camera = index_;
    e.generation = ctx->generation;
    e.wall_ns = WallNanos();
    if (ctx->continue_ids) {
      arv_buffer_set_frame_id(buffer, ctx->next_id);  // the leader is built after we return
      ctx->next_id = NextGvspId(ctx->next_id);
    }
    e.frame_id = arv_buffer_get_frame_id(buffer);
    last_frame_id_.store(e.frame_id);
    e.width = arv_buffer_get_image_width(buffer);
    e.height = arv_buffer_get_image_height(buffer);
    e.pixel_format = static_cast<uint32_t>(format);
    {
      std::lock_guard<std::mutex> lock(line0_mu_);
      if (pending_pulse_ >= 0) {
        e.source = TriggerSource::kLine0;
        e.trigger_index = pending_pulse_;
        pending_pulse_ = -1;
        arv_fake_camera_write_register(ctx->fake, kRegTriggerSource, kTriggerSourceLine0);
      } else if (ReadReg(ctx->fake, kRegTriggerMode) == 1) {
        e.source = TriggerSource::kSoftware;
        // The "hullcast" device knows when the command came; Aravis' device
        // only lets us see the frame being filled (its trigger poll later).
        trigger_ns = ctx->device ? ctx->device->answering_trigger_wall_ns() : 0;
        if (shared_.trigger_clock != nullptr && shared_.trigger_clock->enabled()) {
          // Exposure time: the command's arrival ("hullcast"), or now, the
          // fill (Aravis' device: its trigger poll), as stamped below.
          const int64_t exposed = trigger_ns != 0 ? trigger_ns : e.wall_ns;
          e.trigger_index = shared_.trigger_clock->IndexOf(exposed);
          e.room_instant = shared_.trigger_clock->InstantOf(exposed);
          ++software_count_;
        } else {
          e.trigger_index = software_count_++;
        }
      } else {
        e.source = TriggerSource::kFreeRun;
        e.trigger_index = freerun_count_++;
      }
    }
    e.scene_frame = shared_.options->first_frame + e.trigger_index;
    e.scene_time_s = shared_.source->TimeOfFrame(e.scene_frame);

    // Drop fault: every packet of this frame is lost on the wire (the device's own
    // GVSP loss ratio, set for exactly this frame: the packets go out after we return).
    e.dropped = shared_.plan.DropsFrame(index_, e.trigger_index);
    if (ctx->device) {
      ctx->device->SetDropping(e.dropped);  // for this frame only
    } else if (e.dropped != ctx->dropping) {
      g_object_set(ctx->gv, "gvsp-lost-ratio", e.dropped ? 1.0 : 0.0, nullptr);
      ctx->dropping = e.dropped;
    }
    e.jitter_ns = shared_.plan.TimestampJitterNs(index_, e.trigger_index);
    // The GVSP timestamp is the start of the exposure, on this host's wall
    // clock: the simulated cameras are PTP cameras whose grandmaster is this
    // host (capture camera_clock: room). For a software trigger on the
    // "hullcast" device it is the command's arrival (a queued frame is sent
    // late, but was exposed then), otherwise when the fake camera filled it
    // (Aravis' own stamp is not the wall clock in every 0.8 release).
    const uint64_t ts = static_cast<uint64_t>(trigger_ns != 0 ? trigger_ns : e.wall_ns);
    e.timestamp_ns = static_cast<uint64_t>(static_cast<int64_t>(ts) + e.jitter_ns);
    if (e.timestamp_ns != arv_buffer_get_timestamp(buffer)) arv_buffer_set_timestamp(buffer, e.timestamp_ns);

    if (buffer != ctx->buffer) {
      // A new stream: the device allocated this buffer for the payload of the
      // registers at stream start, which is what get_payload reports right now.
      ctx->buffer = buffer;
      ctx->capacity = arv_fake_camera_get_payload(ctx->fake);
      g_object_weak_ref(G_OBJECT(buffer), &OnBufferFinalized, ctx);
    }
    size_t ignored = 0;
    auto* data = static_cast<uint8_t*>(const_cast<void*>(arv_buffer_get_data(buffer, &ignored)));
    if (!e.dropped && data != nullptr) {
      Status s;
      if (!IsGvPixelFormat(e.pixel_format)) {
        s = InvalidArgumentError("pixel format 0x" + std::to_string(e.pixel_format) + " is not served");
      } else {
        cv::Mat rgb;
        s = views_.Get(e.scene_frame, index_, &rgb);
        if (s.ok()) {
          s = ConvertRgbToGv(rgb, static_cast<GvPixelFormat>(e.pixel_format), arv_buffer_get_image_x(buffer),
                             arv_buffer_get_image_y(buffer), e.width, e.height, data, ctx->capacity);
        }
      }
      if (!s.ok()) {
        e.rendered = false;
        std::memset(data, 0, ctx->capacity);
        if (render_failures_.fetch_add(1) < 5) L()->warn("{}: frame {}: {}", spec_.id, e.scene_frame, s.ToString());
      }
    }
    int64_t next = e.scene_frame + 1;
    if (e.source == TriggerSource::kSoftware && shared_.trigger_clock != nullptr && shared_.trigger_clock->enabled()) {
      // The next frame shows the instant of the next trigger this camera takes:
      // the one waiting already, or the next tick's. (Not simply this one's
      // + 1: a camera that is ignoring triggers, or one in lockstep, skips
      // instants, and a wrong guess costs a render on this thread.)
      const int64_t waiting = ctx->device ? ctx->device->waiting_trigger_wall_ns() : 0;
      const int64_t at = waiting != 0 ? waiting : WallNanos() + static_cast<int64_t>(0.5e9 / shared_.trigger_clock->rate_hz());
      next = std::max(next, shared_.options->first_frame + shared_.trigger_clock->Peek(at));
    }
    views_.Request(next);
    frames_.fetch_add(1);
    if (e.dropped) dropped_.fetch_add(1);
    shared_.record->Add(e);
  }

  uint64_t frames() const { return frames_.load(); }
  uint64_t dropped() const { return dropped_.load(); }
  uint64_t render_failures() const { return render_failures_.load(); }
  uint64_t line0_overruns() const { return line0_overruns_.load(); }
  int outages() const { return outages_.load(); }

 private:
  const int index_;
  const GvCameraSpec spec_;
  const Shared& shared_;
  ViewCache& views_;

  mutable std::mutex device_mu_;  // ctx_ (device lifetime); order: device_mu_ before line0_mu_
  std::unique_ptr<DeviceContext> ctx_;
  int generation_ = 0;
  std::vector<uint8_t> snapshot_;  // registers kept over a link outage
  std::atomic<uint64_t> last_frame_id_{0};

  std::mutex line0_mu_;
  int64_t pending_pulse_ = -1;
  int64_t software_count_ = 0;  // device thread only (under line0_mu_)
  int64_t freerun_count_ = 0;

  std::atomic<uint64_t> frames_{0}, dropped_{0}, render_failures_{0}, line0_overruns_{0};
  std::atomic<int> outages_{0};
};

void FillThunk(ArvBuffer* buffer, void* data, guint32, guint32, ArvPixelFormat format) {
  if (buffer == nullptr || data == nullptr) return;
  auto* ctx = static_cast<DeviceContext*>(data);
  ctx->server->Fill(ctx, buffer, format);
}

}  // namespace

// ---------------------------------------------------------------------------

Status ServeOptions::Validate(int num_cameras) const {
  if (device != "hullcast" && device != "aravis") {
    return InvalidArgumentError("serve.device: '" + device + "' is not hullcast or aravis");
  }
  if (!(trigger_poll_hz > 0 && trigger_poll_hz <= 5000)) {
    return InvalidArgumentError("serve.trigger_poll_hz: " + std::to_string(trigger_poll_hz) + " is not in (0, 5000]");
  }
  if (!(line0_rate_hz >= 0 && line0_rate_hz <= trigger_poll_hz)) {
    return InvalidArgumentError("serve.line0_rate_hz: " + std::to_string(line0_rate_hz) +
                                " is not in [0, trigger_poll_hz]");
  }
  if (first_frame < 0) return InvalidArgumentError("serve.first_frame: must be >= 0");
  if (!(trigger_clock_hz >= 0 && trigger_clock_hz <= 1000)) {
    return InvalidArgumentError("serve.trigger_clock_hz: " + std::to_string(trigger_clock_hz) + " is not in [0, 1000]");
  }
  if (prefetch_threads < 0 || prefetch_threads > 64) {
    return InvalidArgumentError("serve.prefetch_threads: " + std::to_string(prefetch_threads) + " is not in [0, 64]");
  }
  if (prefetch_nice < 0 || prefetch_nice > 19) {
    return InvalidArgumentError("serve.prefetch_nice: " + std::to_string(prefetch_nice) + " is not in [0, 19]");
  }
  if (prerender_frames < 0 || prerender_frames > 100000) {
    return InvalidArgumentError("serve.prerender_frames: " + std::to_string(prerender_frames) +
                                " is not in [0, 100000]");
  }
  if (prefetch_ahead < 1 || prefetch_ahead > 8) {
    return InvalidArgumentError("serve.prefetch_ahead: " + std::to_string(prefetch_ahead) + " is not in [1, 8]");
  }
  if (packet_size < 576 || packet_size > 65000) {
    return InvalidArgumentError("serve.packet_size: " + std::to_string(packet_size) + " is not in [576, 65000]");
  }
  HC_RETURN_IF_ERROR(ParseGvPixelFormat(pixel_format).status().WithContext("serve.pixel_format"));
  HC_RETURN_IF_ERROR(ParseIpv4(first_address, "serve.first_address").status());
  if (serial_prefix.size() + 2 >= kSerialMax) {
    return InvalidArgumentError("serve.serial_prefix: '" + serial_prefix + "' leaves no room for the number (serials < 16 characters)");
  }
  std::set<std::string> addresses, serials;
  for (size_t i = 0; i < cameras.size(); ++i) {
    const auto& c = cameras[i];
    const std::string w = "serve.cameras[" + std::to_string(i) + "]";
    HC_RETURN_IF_ERROR(ParseIpv4(c.address, w + ".address").status());
    if (c.serial.empty() || c.serial.size() >= kSerialMax) {
      return InvalidArgumentError(w + ".serial: '" + c.serial + "' must have 1..15 characters");
    }
    if (!addresses.insert(c.address).second) return InvalidArgumentError(w + ".address: " + c.address + " used twice");
    if (!serials.insert(c.serial).second) return InvalidArgumentError(w + ".serial: " + c.serial + " used twice");
  }
  return faults.Validate(num_cameras);
}

Result<ServeOptions> ServeOptions::FromConfig(const StudioConfig& config) {
  ServeOptions o;
  o.line0_rate_hz = config.frame_rate;
  o.trigger_clock_hz = config.frame_rate;
  for (const auto& c : config.cameras) {
    if (c.backend != "aravis") continue;
    GvCameraSpec spec;
    spec.id = c.id;
    spec.address = c.address;
    spec.serial = c.serial;
    auto pf = ParseGvPixelFormat(c.pixel_format.empty() ? "RGB8" : c.pixel_format);
    if (!pf.ok()) return pf.status().WithContext(config.source + ": cameras[" + c.id + "].pixel_format");
    spec.pixel_format = *pf;
    o.cameras.push_back(spec);
  }
  const std::string where = config.source + ": sim.serve";
  const YAML::Node serve = config.sim.IsMap() ? config.sim["serve"] : YAML::Node();
  if (serve.IsDefined() && !serve.IsNull()) {
    if (!serve.IsMap()) return InvalidArgumentError(where + ": expected a map");
    static const std::set<std::string> known = {"first_address", "serial_prefix", "pixel_format", "line0_rate_hz",
                                                "trigger_poll_hz", "first_frame", "prefetch", "prefetch_threads", "prefetch_ahead", "prefetch_nice",
                                                "prerender_frames",
                                                "config_out", "packet_size",
                                                "trigger_log", "device", "trigger_clock_hz"};
    for (const auto& kv : serve) {
      const std::string key = kv.first.as<std::string>();
      if (!known.count(key)) return InvalidArgumentError(where + ": unknown key '" + key + "'");
      if (!kv.second.IsScalar()) return InvalidArgumentError(where + "." + key + ": expected a scalar");
      try {
        if (key == "first_address") o.first_address = kv.second.as<std::string>();
        else if (key == "serial_prefix") o.serial_prefix = kv.second.as<std::string>();
        else if (key == "pixel_format") o.pixel_format = kv.second.as<std::string>();
        else if (key == "line0_rate_hz") o.line0_rate_hz = kv.second.as<double>();
        else if (key == "trigger_poll_hz") o.trigger_poll_hz = kv.second.as<double>();
        else if (key == "first_frame") o.first_frame = kv.second.as<int64_t>();
        else if (key == "prefetch") o.prefetch = kv.second.as<bool>();
        else if (key == "prefetch_threads") o.prefetch_threads = kv.second.as<int>();
        else if (key == "prefetch_ahead") o.prefetch_ahead = kv.second.as<int>();
        else if (key == "prefetch_nice") o.prefetch_nice = kv.second.as<int>();
        else if (key == "prerender_frames") o.prerender_frames = kv.second.as<int>();
        else if (key == "packet_size") o.packet_size = kv.second.as<int>();
        else if (key == "config_out") o.config_out = kv.second.as<std::string>();
        else if (key == "trigger_log") o.trigger_log = kv.second.as<std::string>();
        else if (key == "device") o.device = kv.second.as<std::string>();
        else if (key == "trigger_clock_hz") o.trigger_clock_hz = kv.second.as<double>();
      } catch (const YAML::Exception&) {
        return InvalidArgumentError(where + "." + key + ": cannot read '" + kv.second.Scalar() + "'");
      }
    }
  }
  HC_ASSIGN_OR_RETURN(o.faults, FaultOptions::FromYaml(config.sim, config.source));
  // The served config keeps everything else of the file the room came from.
  if (std::ifstream in(config.source); in) {
    std::ostringstream text;
    text << in.rdbuf();
    o.base_config_yaml = text.str();
  }
  Status s = o.Validate();
  if (!s.ok()) return s.WithContext(config.source);
  return o;
}

std::string ServeReport::ToString() const {
  std::ostringstream out;
  out << "served " << cameras.size() << " GigE Vision cameras for " << seconds << " s, " << line0_pulses
      << " Line0 pulses, " << outages << " outages";
  for (size_t i = 0; i < cameras.size(); ++i) {
    out << "\n  " << cameras[i].id << "  " << cameras[i].address << "  " << cameras[i].serial << "  "
        << GvPixelFormatName(cameras[i].pixel_format) << "  frames " << (i < frames.size() ? frames[i] : 0)
        << "  dropped " << (i < dropped.size() ? dropped[i] : 0) << "  render failures "
        << (i < render_failures.size() ? render_failures[i] : 0);
  }
  if (!config_path.empty()) out << "\n  studio config: " << config_path;
  return out.str();
}

Status CheckInterfaceAddresses(const std::vector<std::string>& addresses) {
  ifaddrs* list = nullptr;
  if (getifaddrs(&list) != 0) return IoError("getifaddrs failed: " + std::string(std::strerror(errno)));
  std::set<std::string> present;
  for (ifaddrs* i = list; i != nullptr; i = i->ifa_next) {
    if (i->ifa_addr != nullptr && i->ifa_addr->sa_family == AF_INET) {
      present.insert(Ipv4String(reinterpret_cast<sockaddr_in*>(i->ifa_addr)->sin_addr));
    }
  }
  freeifaddrs(list);
  std::vector<std::string> missing;
  for (const auto& a : addresses) {
    if (!present.count(a)) missing.push_back(a);
  }
  if (missing.empty()) return Status::Ok();
  std::string list_text;
  for (const auto& m : missing) list_text += (list_text.empty() ? "" : ", ") + m;
  return UnavailableError("no network interface carries " + list_text +
                          "; the GigE Vision fake cameras bind only to an interface's address. Add them with "
                          "`deploy/loopback-aliases` as root (ip addr add 127.0.0.N/8 dev lo)");
}

Result<std::string> ServedStudioYaml(const std::string& base_yaml, const std::vector<GvCameraSpec>& cameras) {
  YAML::Node root;
  try {
    root = YAML::Load(base_yaml.empty() ? std::string(DefaultStudioYaml()) : base_yaml);
  } catch (const YAML::Exception& e) {
    return InvalidArgumentError(std::string("base studio config: ") + e.what());
  }
  if (!root.IsMap()) return InvalidArgumentError("base studio config: not a map");
  std::map<std::string, YAML::Node> old;
  if (root["cameras"].IsSequence()) {
    for (const auto& c : root["cameras"]) {
      if (c.IsMap() && c["id"].IsScalar()) old[c["id"].as<std::string>()] = YAML::Clone(c);
    }
  }
  std::string host = "local";
  if (root["hosts"].IsSequence() && root["hosts"].size() > 0 && root["hosts"][0]["name"].IsScalar()) {
    host = root["hosts"][0]["name"].as<std::string>();
  }
  YAML::Node list(YAML::NodeType::Sequence);
  for (const auto& c : cameras) {
    YAML::Node n = old.count(c.id) ? old[c.id] : YAML::Node(YAML::NodeType::Map);
    n["id"] = c.id;
    n["backend"] = "aravis";
    if (!n["host"].IsDefined()) n["host"] = host;
    n["address"] = c.address;
    n["serial"] = c.serial;
    n["pixel_format"] = GvPixelFormatName(c.pixel_format);
    n.SetStyle(YAML::EmitterStyle::Flow);
    list.push_back(n);
  }
  root["cameras"] = list;
  YAML::Emitter e;
  e << root;
  std::string text = std::string("# Written by hullcast sim --serve: the served GigE Vision cameras.\n") + e.c_str() + "\n";
  auto parsed = ParseStudioConfig(text, "served studio config");
  if (!parsed.ok()) return parsed.status();
  HC_RETURN_IF_ERROR(parsed->Validate());
  return text;
}

// ---------------------------------------------------------------------------

struct GvServer::Impl {
  ServeOptions options;
  Shared shared;
  std::unique_ptr<TriggerRecord> record;
  std::unique_ptr<TriggerClock> trigger_clock;
  std::unique_ptr<ViewCache> views;  // before cameras: outlives their device threads
  std::vector<GvCameraSpec> specs;
  std::vector<std::unique_ptr<CameraServer>> cameras;
  std::string config_path;
  int64_t start_ns = 0;

  std::mutex mu;
  std::condition_variable cv;
  bool stop = false;
  std::atomic<int64_t> pulses{0};
  std::thread sync;
  bool stopped = false;

  void SyncLoop();
};

void GvServer::Impl::SyncLoop() {
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  struct Event {
    Clock::time_point at;
    int camera;
    bool down;
    OutageMode mode;
  };
  std::vector<Event> events;
  for (const auto& o : options.faults.outages) {
    const auto at = t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(o.at_s));
    const auto back = at + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(o.duration_s));
    events.push_back({at, o.camera, true, o.mode});
    events.push_back({back, o.camera, false, o.mode});
  }
  std::stable_sort(events.begin(), events.end(), [](const Event& a, const Event& b) { return a.at < b.at; });
  size_t next_event = 0;
  const bool line0 = options.line0_rate_hz > 0;
  const auto period = line0 ? std::chrono::duration_cast<Clock::duration>(
                                  std::chrono::duration<double>(1.0 / options.line0_rate_hz))
                            : Clock::duration::zero();
  int64_t next_pulse = 0;
  std::unique_lock<std::mutex> lock(mu);
  while (!stop) {
    auto wake = Clock::time_point::max();
    if (line0) wake = t0 + next_pulse * period;
    if (next_event < events.size()) wake = std::min(wake, events[next_event].at);
    if (wake == Clock::time_point::max()) {
      cv.wait(lock, [&] { return stop; });
      break;
    }
    if (cv.wait_until(lock, wake, [&] { return stop; })) break;
    lock.unlock();
    const auto now = Clock::now();
    if (line0 && now >= t0 + next_pulse * period) {
      // Pulse numbers are locked to time (pulse p at t0 + p / rate): pulses this
      // thread was too late for are skipped, not fired late.
      const int64_t due = (now - t0) / period;
      next_pulse = std::max(next_pulse, due);
      for (auto& c : cameras) c->Pulse(next_pulse);
      ++next_pulse;
      pulses.store(next_pulse);
    }
    while (next_event < events.size() && events[next_event].at <= now) {
      const Event& ev = events[next_event++];
      Status s = ev.down ? cameras[ev.camera]->TakeDown(ev.mode) : cameras[ev.camera]->BringUp();
      if (!s.ok()) L()->error("outage of {}: {}", specs[ev.camera].id, s.ToString());
    }
    lock.lock();
  }
}

GvServer::GvServer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
GvServer::~GvServer() { Stop(); }

Result<std::unique_ptr<GvServer>> GvServer::Start(const GvFrameSource& source, const ServeOptions& options) {
  const int n = source.num_cameras();
  if (n <= 0) return InvalidArgumentError("GvServer: the frame source has no cameras");
  HC_RETURN_IF_ERROR(options.Validate(n));
  auto impl = std::make_unique<Impl>();
  impl->options = options;
  impl->record = std::make_unique<TriggerRecord>(n);
  impl->shared.source = &source;
  impl->shared.options = &impl->options;
  impl->shared.plan = FaultPlan(options.faults);
  impl->shared.record = impl->record.get();
  impl->trigger_clock = std::make_unique<TriggerClock>(options.trigger_clock_hz);
  impl->shared.trigger_clock = impl->trigger_clock.get();
  impl->views = std::make_unique<ViewCache>(source, options.prefetch, options.prefetch_threads, options.prefetch_ahead,
                                             options.prefetch_nice, options.first_frame, options.prerender_frames);
  impl->shared.views = impl->views.get();
  if (!options.trigger_log.empty()) HC_RETURN_IF_ERROR(impl->record->OpenLog(options.trigger_log));

  HC_ASSIGN_OR_RETURN(in_addr first, ParseIpv4(options.first_address, "serve.first_address"));
  HC_ASSIGN_OR_RETURN(GvPixelFormat default_format, ParseGvPixelFormat(options.pixel_format));
  std::vector<std::string> addresses;
  for (int i = 0; i < n; ++i) {
    GvCameraSpec spec;
    if (i < static_cast<int>(options.cameras.size())) {
      spec = options.cameras[i];
      if (spec.id.empty()) spec.id = source.camera_id(i);
    } else {
      const uint32_t host = ntohl(first.s_addr) + static_cast<uint32_t>(i);
      if ((host & 0xffu) == 0xffu || (host & 0xffu) == 0u) {
        return InvalidArgumentError("serve.first_address " + options.first_address + " + " + std::to_string(i) +
                                    " leaves the subnet; set sim.serve.first_address lower");
      }
      in_addr a{};
      a.s_addr = htonl(host);
      spec.address = Ipv4String(a);
      char serial[32];
      std::snprintf(serial, sizeof(serial), "%s%02d", options.serial_prefix.c_str(), i);
      spec.serial = serial;
      spec.id = source.camera_id(i);
      spec.pixel_format = default_format;
    }
    addresses.push_back(spec.address);
    impl->specs.push_back(spec);
  }
  {
    std::set<std::string> seen_addr, seen_serial;
    for (const auto& spec : impl->specs) {
      if (!seen_addr.insert(spec.address).second) {
        return InvalidArgumentError("serve: two cameras at " + spec.address +
                                    " (the config's cameras[] and the generated ones overlap; set sim.serve.first_address)");
      }
      if (!seen_serial.insert(spec.serial).second) return InvalidArgumentError("serve: serial " + spec.serial + " used twice");
    }
  }
  HC_RETURN_IF_ERROR(CheckInterfaceAddresses(addresses));
  for (int i = 0; i < n; ++i) {
    impl->cameras.push_back(std::make_unique<CameraServer>(i, impl->specs[i], impl->shared));
    Status s = impl->cameras.back()->Create(nullptr);
    if (!s.ok()) return s;  // ~Impl destroys the cameras already up
  }
  impl->start_ns = MonotonicNanos();
  if (!options.config_out.empty()) {
    HC_ASSIGN_OR_RETURN(std::string yaml, ServedStudioYaml(options.base_config_yaml, impl->specs));
    std::ofstream out(options.config_out, std::ios::trunc);
    out << yaml;
    if (!out) return IoError(options.config_out + ": cannot write the served studio config");
    impl->config_path = options.config_out;
  }
  Impl* raw = impl.get();
  impl->sync = std::thread([raw] { raw->SyncLoop(); });
  for (const auto& s : impl->specs) {
    L()->info("serving {} as GigE Vision camera {} at {} ({})", s.id, s.serial, s.address,
              GvPixelFormatName(s.pixel_format));
  }
  return std::unique_ptr<GvServer>(new GvServer(std::move(impl)));
}

void GvServer::Stop() {
  if (!impl_) return;
  {
    std::lock_guard<std::mutex> lock(impl_->mu);
    impl_->stop = true;
  }
  impl_->cv.notify_all();
  if (impl_->sync.joinable()) impl_->sync.join();
  for (auto& c : impl_->cameras) c->Destroy(nullptr);
  if (!impl_->stopped) {
    impl_->stopped = true;
    L()->info("served views: {}", impl_->views->Summary());
  }
}

int GvServer::num_cameras() const { return static_cast<int>(impl_->specs.size()); }
const std::vector<GvCameraSpec>& GvServer::cameras() const { return impl_->specs; }
TriggerRecord& GvServer::record() { return *impl_->record; }
const TriggerRecord& GvServer::record() const { return *impl_->record; }
const FaultPlan& GvServer::fault_plan() const { return impl_->shared.plan; }
int64_t GvServer::line0_pulses() const { return impl_->pulses.load(); }

Status GvServer::TakeDown(int camera, OutageMode mode) {
  if (camera < 0 || camera >= num_cameras()) return InvalidArgumentError("TakeDown: no camera " + std::to_string(camera));
  return impl_->cameras[camera]->TakeDown(mode);
}
Status GvServer::BringUp(int camera) {
  if (camera < 0 || camera >= num_cameras()) return InvalidArgumentError("BringUp: no camera " + std::to_string(camera));
  return impl_->cameras[camera]->BringUp();
}
bool GvServer::IsUp(int camera) const {
  return camera >= 0 && camera < num_cameras() && impl_->cameras[camera]->IsUp();
}

ServeReport GvServer::Report() const {
  ServeReport r;
  r.cameras = impl_->specs;
  r.config_path = impl_->config_path;
  for (const auto& c : impl_->cameras) {
    r.frames.push_back(c->frames());
    r.dropped.push_back(c->dropped());
    r.render_failures.push_back(c->render_failures());
    r.line0_overruns.push_back(c->line0_overruns());
    r.outages += c->outages();
  }
  r.line0_pulses = impl_->pulses.load();
  r.seconds = (MonotonicNanos() - impl_->start_ns) * 1e-9;
  return r;
}

}  // namespace hullcast::sim
