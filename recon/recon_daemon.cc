#include "recon/recon_daemon.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <set>
#include <thread>

#include "core/clock.h"
#include "core/log.h"

namespace hullcast::recon {
namespace {

constexpr const char* kViewSetTopic = "viewset";
constexpr const char* kMeshTopic = "mesh";

Status CheckKeys(const YAML::Node& section, const std::set<std::string>& known, const std::string& where) {
  if (!section.IsDefined() || section.IsNull()) return Status::Ok();
  if (!section.IsMap()) return InvalidArgumentError(where + ": expected a map");
  return CheckKnownKeys(section, known, where);
}

int64_t MsToNs(double ms) { return static_cast<int64_t>(std::llround(ms * 1e6)); }

// Makes a socket, with CURVE by attach direction, and returns it with the
// address it is attached to (the resolved port when bound to "*").
Result<std::pair<zmq::socket_t, std::string>> Open(zmq::socket_type type, const std::string& spec,
                                                   transport::Attach default_attach, transport::SocketOptions so,
                                                   const SecurityConfig& security, const std::string& what) {
  auto endpoint = transport::Endpoint::Parse(spec, default_attach);
  if (!endpoint.ok()) return endpoint.status().WithContext(what);
  HC_ASSIGN_OR_RETURN(so.curve, transport::CurveFor(security, endpoint->attach));
  auto socket = transport::MakeSocket(type, *endpoint, so);
  if (!socket.ok()) return socket.status().WithContext(what + " " + endpoint->ToString());
  std::string address =
      endpoint->attach == transport::Attach::kBind ? transport::LastEndpoint(*socket) : endpoint->address;
  return std::pair{std::move(socket).value(), std::move(address)};
}

// Periodic summary lines (DESIGN.md §6: summaries are logged).
class Ticker {
 public:
  explicit Ticker(double interval_s) : interval_ns_(interval_s > 0 ? MsToNs(interval_s * 1e3) : 0) {}
  bool Due() {
    if (interval_ns_ == 0) return false;
    const int64_t now = MonotonicNanos();
    if (now < next_) return false;
    const bool first = next_ == 0;
    next_ = now + interval_ns_;
    return !first;
  }

 private:
  int64_t interval_ns_;
  int64_t next_ = 0;
};

}  // namespace

// --- options -------------------------------------------------------------------

Result<ReconOptions> ReconOptions::FromConfig(const StudioConfig& config) {
  ReconOptions o;
  const std::string where = config.source + ": recon";
  const YAML::Node& s = config.recon;
  std::set<std::string> keys = {"workers", "min_cameras", "deadline_ms", "max_frames_in_flight", "reorder_window",
                                 "max_wait_ms", "worker_queue", "push_hwm", "calibration", "summary_interval_s",
                                 "epvh_parallel", "adaptive_wait", "absent_after_frames", "max_age_ms",
                                 "push_queue", "adaptive_deadline"};
  keys.insert(WorkerOptions::ConfigKeys().begin(), WorkerOptions::ConfigKeys().end());
  HC_RETURN_IF_ERROR(CheckKeys(s, keys, where));
  for (const auto& c : config.cameras) o.assembler.expected_camera_ids.push_back(c.id);
  o.assembler.deadline_ns = MsToNs(1.5 * 1000.0 / config.frame_rate);
  int min_cameras = static_cast<int>(o.assembler.min_cameras);
  double deadline_ms = o.assembler.deadline_ns * 1e-6;
  int in_flight = static_cast<int>(o.assembler.max_frames_in_flight);
  int window = static_cast<int>(o.sequencer.reorder_window);
  double max_wait_ms = o.sequencer.max_wait_ns * 1e-6;
  int queue = static_cast<int>(o.worker_queue);
  int push_queue = static_cast<int>(o.push_queue);
  // 25 frame periods (1 s at 25 Hz): far beyond a pool that keeps up, and
  // beyond a pool slowed down by a loaded host (EPVH at 250 ms was seen on
  // the shared 2-core CI machine, where tests expect every frame); it cuts
  // the seconds-long backlog of a saturated pool, where frames waited 45 s.
  double max_age_ms = 25 * 1000.0 / config.frame_rate;
  HC_RETURN_IF_ERROR(ReadOptional(s, "workers", where, &o.workers));
  HC_RETURN_IF_ERROR(ReadOptional(s, "min_cameras", where, &min_cameras));
  HC_RETURN_IF_ERROR(ReadOptional(s, "deadline_ms", where, &deadline_ms));
  HC_RETURN_IF_ERROR(ReadOptional(s, "max_frames_in_flight", where, &in_flight));
  HC_RETURN_IF_ERROR(ReadOptional(s, "reorder_window", where, &window));
  HC_RETURN_IF_ERROR(ReadOptional(s, "max_wait_ms", where, &max_wait_ms));
  HC_RETURN_IF_ERROR(ReadOptional(s, "worker_queue", where, &queue));
  HC_RETURN_IF_ERROR(ReadOptional(s, "max_age_ms", where, &max_age_ms));
  HC_RETURN_IF_ERROR(ReadOptional(s, "push_hwm", where, &o.push_hwm));
  HC_RETURN_IF_ERROR(ReadOptional(s, "push_queue", where, &push_queue));
  HC_RETURN_IF_ERROR(ReadOptional(s, "calibration", where, &o.calibration));
  HC_RETURN_IF_ERROR(ReadOptional(s, "summary_interval_s", where, &o.summary_interval_s));
  HC_RETURN_IF_ERROR(ReadOptional(s, "epvh_parallel", where, &o.worker.epvh.parallel));
  // One switch for oneTBB inside a frame: EPVH and the colour pass (its
  // JPEG decodes and per-vertex visibility), so a room that runs its
  // workers serial (many worker processes on few cores) runs them fully serial.
  o.worker.colour_options.parallel = o.worker.epvh.parallel;
  HC_RETURN_IF_ERROR(ReadOptional(s, "adaptive_wait", where, &o.sequencer.adaptive_wait));
  // The live assembler adapts its deadline to the cameras' arrival spread
  // (recon/assembler.h) over the last 4 s of frames; deadline_ms is its cap.
  bool adaptive_deadline = true;
  HC_RETURN_IF_ERROR(ReadOptional(s, "adaptive_deadline", where, &adaptive_deadline));
  o.assembler.adaptive_window = adaptive_deadline ? static_cast<size_t>(std::max(20.0, std::round(4 * config.frame_rate))) : 0;
  int absent_after = static_cast<int>(o.assembler.absent_after_frames);
  HC_RETURN_IF_ERROR(ReadOptional(s, "absent_after_frames", where, &absent_after));
  if (s.IsDefined() && s.IsMap()) HC_RETURN_IF_ERROR(o.worker.ReadConfig(s, where));  // colour, encoding, draco_*
  // Negative counts would wrap in size_t: reject them by name.
  for (auto [key, v] : {std::pair{"min_cameras", min_cameras}, std::pair{"max_frames_in_flight", in_flight},
                        std::pair{"reorder_window", window}, std::pair{"worker_queue", queue},
                        std::pair{"push_queue", push_queue},
                        std::pair{"absent_after_frames", absent_after}}) {
    if (v < 0) return InvalidArgumentError(where + ": " + key + ": " + std::to_string(v) + " is negative");
  }
  if (!(deadline_ms > 0)) return InvalidArgumentError(where + ": deadline_ms: must be positive");
  if (!(max_wait_ms >= 0)) return InvalidArgumentError(where + ": max_wait_ms: must not be negative");
  if (!(max_age_ms >= 0)) return InvalidArgumentError(where + ": max_age_ms: must not be negative (0 = never stale)");
  o.worker.max_age_ns = MsToNs(max_age_ms);
  o.assembler.min_cameras = static_cast<size_t>(min_cameras);
  o.assembler.deadline_ns = MsToNs(deadline_ms);
  o.assembler.max_frames_in_flight = static_cast<size_t>(in_flight);
  o.assembler.absent_after_frames = static_cast<uint64_t>(absent_after);
  o.sequencer.reorder_window = static_cast<size_t>(window);
  o.sequencer.max_wait_ns = MsToNs(max_wait_ms);
  // The sequencer's wait for a missing predecessor runs from the head's
  // assembled time with the default slack: the assembler emits in id order
  // (recon/assembler.h), so no assembler deadline is added to it.
  o.worker_queue = static_cast<size_t>(queue);
  o.push_queue = static_cast<size_t>(push_queue);
  if (Status st = o.Validate(); !st.ok()) return st.WithContext(where);
  return o;
}

Status ReconOptions::Validate() const {
  if (workers < 1 || workers > 256) return InvalidArgumentError("workers: " + std::to_string(workers) + " is not in 1..256");
  HC_RETURN_IF_ERROR(assembler.Validate());
  HC_RETURN_IF_ERROR(sequencer.Validate());
  HC_RETURN_IF_ERROR(worker.Validate());
  if (worker_queue == 0 || worker_queue > 1024) return InvalidArgumentError("worker_queue must be in 1..1024");
  if (push_queue == 0) return InvalidArgumentError("push_queue must be at least 1");
  if (push_hwm < 1) return InvalidArgumentError("push_hwm must be at least 1");
  if (!(summary_interval_s >= 0)) return InvalidArgumentError("summary_interval_s must not be negative");
  return Status::Ok();
}

Result<std::vector<CameraCalibration>> LoadReconCalibration(const StudioConfig& config, const ReconOptions& options) {
  const std::string& path = !options.calibration.empty() ? options.calibration : config.calibration;
  if (path.empty()) return NotFoundError(config.source + ": neither recon.calibration nor calibration names a file");
  HC_ASSIGN_OR_RETURN(auto cameras, ReadCalibration(path));
  std::set<std::string> calibrated;
  for (const auto& c : cameras) calibrated.insert(c.id);
  for (const auto& c : config.cameras) {
    if (!calibrated.count(c.id)) return NotFoundError(path + ": camera '" + c.id + "' of the config is not calibrated");
  }
  return cameras;
}

Result<ReconRole> ParseReconRole(const std::string& name) {
  if (name == "assembler") return ReconRole::kAssembler;
  if (name == "worker") return ReconRole::kWorker;
  if (name == "sequencer") return ReconRole::kSequencer;
  if (name == "all") return ReconRole::kAll;
  return InvalidArgumentError("role '" + name + "' is not one of assembler, worker, sequencer, all");
}

// --- assembler -------------------------------------------------------------------

Result<std::unique_ptr<AssemblerDaemon>> AssemblerDaemon::Create(const Options& options) {
  HC_RETURN_IF_ERROR(options.assembler.Validate());
  HC_RETURN_IF_ERROR(options.dispatch.Validate());
  if (options.push_queue == 0) return InvalidArgumentError("assembler: push_queue must be at least 1");
  transport::SocketOptions sub_options;
  HC_ASSIGN_OR_RETURN(auto sub, Open(zmq::socket_type::sub, options.capture_endpoint, transport::Attach::kConnect,
                                     sub_options, options.security, "assembler capture SUB"));
  transport::SocketOptions router_options;
  router_options.send_hwm = options.push_hwm;
  router_options.send_timeout = std::chrono::milliseconds(0);
  HC_ASSIGN_OR_RETURN(auto router, Open(zmq::socket_type::router, options.push_endpoint, transport::Attach::kBind,
                                        router_options, options.security, "assembler ROUTER"));
  try {
    // A ViewSet for a worker ZeroMQ no longer has a route to fails the send
    // (EHOSTUNREACH) instead of vanishing: the assembler then forgets that
    // worker and gives the frame to another.
    router.first.set(zmq::sockopt::router_mandatory, 1);
  } catch (const zmq::error_t& e) {
    return InternalError(std::string("assembler ROUTER: ") + e.what());
  }
  std::unique_ptr<AssemblerDaemon> d(new AssemblerDaemon(options, std::move(sub.first), std::move(router.first)));
  d->capture_address_ = std::move(sub.second);
  d->push_address_ = std::move(router.second);
  return d;
}

AssemblerDaemon::AssemblerDaemon(const Options& o, zmq::socket_t sub, zmq::socket_t router)
    : options_(o),
      sub_(std::move(sub)),
      router_(std::move(router)),
      assembler_(o.assembler),
      dispatch_(o.dispatch) {}

AssemblerSummary AssemblerDaemon::Snapshot() const {
  std::lock_guard<std::mutex> lock(mu_);
  return snapshot_;
}

void AssemblerDaemon::ReadReports(int64_t now_ns) {
  for (int i = 0; i < 10000; ++i) {
    std::vector<zmq::message_t> frames;
    try {
      zmq::message_t part;
      if (!router_.recv(part, zmq::recv_flags::dontwait)) break;
      bool more = part.more();
      frames.push_back(std::move(part));
      while (more) {
        zmq::message_t next;
        if (!router_.recv(next, zmq::recv_flags::dontwait)) break;
        more = next.more();
        frames.push_back(std::move(next));
      }
    } catch (const zmq::error_t& e) {
      if (e.num() == ETERM) return;
      Log("recon")->warn("assembler: receive from the workers: {}", e.what());
      return;
    }
    // [routing id, topic, payload]
    if (frames.size() != 3 || frames[1].to_string_view() != kWorkerReportTopic) {
      ++bad_reports_;
      Log("recon")->debug("assembler: unexpected {}-frame message from a worker", frames.size());
      continue;
    }
    auto report = ParseWorkerReport(frames[2].to_string_view());
    if (!report.ok()) {
      ++bad_reports_;
      Log("recon")->debug("assembler: {}", report.status().ToString());
      continue;
    }
    dispatch_.OnReport(frames[0].to_string(), *report, now_ns);
  }
}

void AssemblerDaemon::Enqueue(std::vector<v1::ViewSet>& sets) {
  for (auto& set : sets) {
    if (pending_.size() >= options_.push_queue) {
      // Every worker busy for push_queue frames: the oldest goes (live stream).
      pending_.pop_front();
      ++push_dropped_;
    }
    pending_.push_back(std::move(set));
  }
  sets.clear();
}

void AssemblerDaemon::Dispatch(int64_t now_ns) {
  while (!pending_.empty()) {
    const std::optional<std::string> worker = dispatch_.Pick();
    if (!worker) return;
    v1::ViewSet& set = pending_.front();
    // previous_frame_id as sent, not as assembled: a frame dropped in the
    // queue above is as gone as one the assembler dropped. No previous from
    // the assembler = a new trigger sequence: none here either.
    if (set.has_previous_frame_id() && last_sent_ && *last_sent_ < set.frame_id()) {
      set.set_previous_frame_id(*last_sent_);
    } else {
      set.clear_previous_frame_id();
    }
    auto payload = transport::SerializeToFrame(set);
    if (!payload.ok()) {
      ++send_errors_;
      Log("recon")->warn("assembler: frame {} not serialized: {}", set.frame_id(), payload.status().ToString());
      pending_.pop_front();
      continue;
    }
    try {
      zmq::message_t id(worker->data(), worker->size());
      zmq::message_t topic(kViewSetTopic, std::strlen(kViewSetTopic));
      if (!router_.send(id, zmq::send_flags::sndmore | zmq::send_flags::dontwait)) {
        // Its pipe is full (HWM): the counts say it has room, so it is not
        // reading; forget it until it reports again.
        dispatch_.Remove(*worker);
        continue;
      }
      (void)router_.send(topic, zmq::send_flags::sndmore);
      (void)router_.send(*payload, zmq::send_flags::none);
    } catch (const zmq::error_t& e) {
      if (e.num() == EHOSTUNREACH) {  // disconnected: try the next worker
        Log("recon")->debug("assembler: worker gone, frame {} goes to another", set.frame_id());
        dispatch_.Remove(*worker);
        continue;
      }
      ++send_errors_;
      Log("recon")->warn("assembler: frame {} not sent: {}", set.frame_id(), e.what());
      pending_.pop_front();
      continue;
    }
    dispatch_.OnSent(*worker, now_ns);
    ++sent_;
    last_sent_ = set.frame_id();
    pending_.pop_front();
  }
}

Status AssemblerDaemon::Run(const std::atomic<bool>& stop) {
  auto log = Log("recon");
  log->info("assembler: views on {}, ViewSets on {} (least-loaded workers), {} cameras, min {}, deadline {} ms{}",
            capture_address_, push_address_, options_.assembler.expected_camera_ids.size(),
            options_.assembler.RequiredViews(), options_.assembler.deadline_ns * 1e-6,
            options_.assembler.adaptive_window > 0 ? " at most (adaptive to the views' arrival spread)" : "");
  Ticker ticker(options_.loop.summary_interval_s);
  std::vector<v1::ViewSet> ready;
  while (!stop.load()) {
    const int64_t now = MonotonicNanos();
    int64_t wait_ns = int64_t{options_.loop.poll_ms} * 1'000'000;
    if (auto d = assembler_.NextDeadline()) wait_ns = std::clamp<int64_t>(*d - now, 0, wait_ns);
    zmq::pollitem_t items[] = {{static_cast<void*>(sub_), 0, ZMQ_POLLIN, 0},
                               {static_cast<void*>(router_), 0, ZMQ_POLLIN, 0}};
    try {
      // Wakes for a view, a worker's report, or the next assembly deadline;
      // nothing on the hot path waits for the poll interval.
      zmq::poll(items, 2, std::chrono::milliseconds((wait_ns + 999'999) / 1'000'000));
    } catch (const zmq::error_t& e) {
      if (e.num() == ETERM) break;
      if (e.num() != EINTR) return InternalError(std::string("assembler poll: ") + e.what());
    }
    // Reports first: a worker that just finished is free for this frame.
    ReadReports(MonotonicNanos());
    for (int i = 0; i < 10000; ++i) {
      auto r = transport::TryReceive(sub_);
      if (!r.ok()) {
        if (r.status().code() == StatusCode::kDataLoss) {  // wrong frame count: a bad message
          std::vector<v1::ViewSet> none;
          (void)assembler_.AddMessage("", "\xff", MonotonicNanos(), &none);
          continue;
        }
        return r.status().WithContext("assembler receive");
      }
      if (!r->has_value()) break;
      (void)assembler_.AddMessage((*r)->topic, (*r)->bytes(), MonotonicNanos(), &ready);
      // Hand a frame over the moment it is ready, not after the backlog.
      if (!ready.empty()) {
        Enqueue(ready);
        Dispatch(MonotonicNanos());
      }
    }
    assembler_.Poll(MonotonicNanos(), &ready);
    Enqueue(ready);
    const int64_t after = MonotonicNanos();
    dispatch_.Expire(after);
    Dispatch(after);
    workers_ = dispatch_.workers();
    {
      std::lock_guard<std::mutex> lock(mu_);
      snapshot_ = assembler_.summary();
    }
    if (ticker.Due()) {
      log->info("assembler: {}; ViewSets sent {}, waiting {}, dropped waiting for a worker {}, send errors {}, "
                "workers {} (free slots {}), bad worker reports {}",
                assembler_.summary().ToString(), sent_.load(), pending_.size(), push_dropped_.load(), send_errors_,
                dispatch_.workers(), dispatch_.FreeSlots(), bad_reports_);
    }
  }
  std::vector<v1::ViewSet> rest;
  assembler_.Flush(MonotonicNanos(), &rest);  // frames still open are partial or dropped
  Enqueue(rest);
  ReadReports(MonotonicNanos());
  Dispatch(MonotonicNanos());
  {
    std::lock_guard<std::mutex> lock(mu_);
    snapshot_ = assembler_.summary();
  }
  log->info("assembler: stopped; {}; ViewSets sent {}, dropped waiting for a worker {}, left unsent {}",
            assembler_.summary().ToString(), sent_.load(), push_dropped_.load(), pending_.size());
  return Status::Ok();
}

// --- worker --------------------------------------------------------------------------

Result<std::unique_ptr<WorkerDaemon>> WorkerDaemon::Create(const Options& options) {
  HC_ASSIGN_OR_RETURN(Worker worker, Worker::Create(options.cameras, options.worker));
  if (options.queue == 0 || options.queue > 1024) return InvalidArgumentError("worker: queue must be in 1..1024");
  transport::SocketOptions dealer_options;
  // Reports are refreshed every poll interval: none is parked on a
  // connection that is not up yet (the next one goes out when it is).
  dealer_options.immediate = true;
  dealer_options.send_hwm = 4;
  dealer_options.recv_hwm = static_cast<int>(options.queue) + 1;
  dealer_options.send_timeout = std::chrono::milliseconds(0);
  HC_ASSIGN_OR_RETURN(auto dealer, Open(zmq::socket_type::dealer, options.pull_endpoint, transport::Attach::kConnect,
                                        dealer_options, options.security, options.name + " DEALER"));
  transport::SocketOptions push_options;
  push_options.send_timeout = std::chrono::milliseconds(0);
  HC_ASSIGN_OR_RETURN(auto push, Open(zmq::socket_type::push, options.push_endpoint, transport::Attach::kConnect,
                                      push_options, options.security, options.name + " PUSH"));
  return std::unique_ptr<WorkerDaemon>(
      new WorkerDaemon(options, std::move(worker), std::move(dealer.first), std::move(push.first)));
}

WorkerDaemon::WorkerDaemon(const Options& o, Worker worker, zmq::socket_t dealer, zmq::socket_t push)
    : options_(o),
      worker_(std::move(worker)),
      dealer_(std::move(dealer)),
      push_(std::move(push), transport::LiveSenderOptions{16}) {}

WorkerSummary WorkerDaemon::Snapshot() const {
  std::lock_guard<std::mutex> lock(mu_);
  return snapshot_;
}

void WorkerDaemon::Report() {
  // Never blocks: a report that cannot go out now is superseded by the next.
  (void)transport::SendBytes(dealer_, kWorkerReportTopic,
                             FormatWorkerReport({finished_, static_cast<uint32_t>(options_.queue)}));
}

Status WorkerDaemon::Run(const std::atomic<bool>& stop) {
  auto log = Log("recon");
  log->info("{}: ViewSets from {} (capacity {}), MeshFrames to {}, {} cameras calibrated", options_.name,
            options_.pull_endpoint, options_.queue, options_.push_endpoint, options_.cameras.size());
  Ticker ticker(options_.loop.summary_interval_s);
  Report();
  while (!stop.load()) {
    auto r = transport::Receive(dealer_, std::chrono::milliseconds(push_.pending() > 0 ? 5 : options_.loop.poll_ms));
    if (r.ok()) {
      std::optional<v1::MeshFrame> notice;
      auto mesh = worker_.ProcessMessage(r->bytes(), &notice);
      ++finished_;
      // Ask for the next frame before sending this one: the assembler can
      // route it while the mesh is on its way to the sequencer.
      Report();
      if (mesh.ok()) {
        if (Status s = push_.Send(kMeshTopic, *mesh); !s.ok()) {
          log->warn("{}: frame {} not sent: {}", options_.name, mesh->frame_id(), s.ToString());
        }
      } else if (mesh.status().code() == StatusCode::kDeadlineExceeded) {
        log->debug("{}: {}", options_.name, mesh.status().ToString());  // stale: counted, normal under overload
      } else {
        log->warn("{}: {}", options_.name, mesh.status().ToString());
      }
      if (notice) {
        // The sequencer settles the frame at once instead of waiting for it.
        if (Status s = push_.Send(kDropNoticeTopic, *notice); s.ok()) {
          ++drop_notices_;
        } else {
          log->warn("{}: drop notice for frame {} not sent: {}", options_.name, notice->frame_id(), s.ToString());
        }
      }
    } else if (r.status().code() == StatusCode::kDeadlineExceeded) {
      Report();  // idle heartbeat: the assembler (maybe restarted) knows this worker is free
    } else if (r.status().code() == StatusCode::kDataLoss) {
      ++finished_;  // a malformed message took nothing to build
      log->warn("{}: {}", options_.name, r.status().ToString());
      Report();
    } else {
      if (r.status().code() == StatusCode::kUnavailable) break;  // context closing
      return r.status().WithContext(options_.name + " receive");
    }
    if (push_.pending() > 0) (void)push_.Flush();
    {
      std::lock_guard<std::mutex> lock(mu_);
      snapshot_ = worker_.summary();
    }
    if (ticker.Due()) {
      log->info("{}: {}; sent {} (drop notices {}), dropped at the push queue {}", options_.name,
                worker_.summary().ToString(), push_.sent(), drop_notices_, push_.dropped());
    }
  }
  (void)push_.FlushUntil(Deadline(std::chrono::milliseconds(200)));
  log->info("{}: stopped; {}", options_.name, worker_.summary().ToString());
  return Status::Ok();
}

// --- sequencer ---------------------------------------------------------------------

Result<std::unique_ptr<SequencerDaemon>> SequencerDaemon::Create(const Options& options) {
  HC_RETURN_IF_ERROR(options.sequencer.Validate());
  transport::SocketOptions pull_options;
  HC_ASSIGN_OR_RETURN(auto pull, Open(zmq::socket_type::pull, options.pull_endpoint, transport::Attach::kBind,
                                      pull_options, options.security, "sequencer PULL"));
  transport::SocketOptions pub_options;
  HC_ASSIGN_OR_RETURN(auto pub, Open(zmq::socket_type::xpub, options.pub_endpoint, transport::Attach::kBind,
                                     pub_options, options.security, "sequencer mesh PUB"));
  std::unique_ptr<SequencerDaemon> d(new SequencerDaemon(options, std::move(pull.first), std::move(pub.first)));
  d->pull_address_ = std::move(pull.second);
  d->pub_address_ = std::move(pub.second);
  return d;
}

SequencerDaemon::SequencerDaemon(const Options& o, zmq::socket_t pull, zmq::socket_t pub)
    : options_(o), pull_(std::move(pull)), pub_(std::move(pub)), sequencer_(o.sequencer) {}

SequencerSummary SequencerDaemon::Snapshot() const {
  std::lock_guard<std::mutex> lock(mu_);
  return snapshot_;
}

void SequencerDaemon::Publish(std::vector<v1::MeshFrame>& frames) {
  for (const auto& f : frames) {
    // PUB never blocks: a slow subscriber loses frames (ZeroMQ per-subscriber HWM).
    if (Status s = transport::Send(pub_, kMeshTopic, f); !s.ok()) {
      ++publish_errors_;
      Log("recon")->debug("sequencer: frame {} not published: {}", f.frame_id(), s.ToString());
    }
  }
  frames.clear();
}

Status SequencerDaemon::Run(const std::atomic<bool>& stop) {
  auto log = Log("recon");
  log->info("sequencer: MeshFrames from {}, published on {} (topic '{}')", pull_address_, pub_address_, kMeshTopic);
  Ticker ticker(options_.loop.summary_interval_s);
  std::vector<v1::MeshFrame> ready;
  while (!stop.load()) {
    const int64_t now = MonotonicNanos();
    int64_t wait_ns = int64_t{options_.loop.poll_ms} * 1'000'000;
    if (auto d = sequencer_.NextDeadline()) wait_ns = std::clamp<int64_t>(*d - now, 0, wait_ns);
    zmq::pollitem_t items[] = {{static_cast<void*>(pull_), 0, ZMQ_POLLIN, 0},
                               {static_cast<void*>(pub_), 0, ZMQ_POLLIN, 0}};
    try {
      zmq::poll(items, 2, std::chrono::milliseconds((wait_ns + 999'999) / 1'000'000));
    } catch (const zmq::error_t& e) {
      if (e.num() == ETERM) break;
      if (e.num() != EINTR) return InternalError(std::string("sequencer poll: ") + e.what());
    }
    // Subscription messages on the XPUB: first byte 1 = subscribe, 0 = unsubscribe.
    for (int i = 0; i < 1000; ++i) {
      zmq::message_t m;
      auto got = pub_.recv(m, zmq::recv_flags::dontwait);
      if (!got) break;
      if (m.size() >= 1) {
        const auto first = static_cast<const unsigned char*>(m.data())[0];
        if (first == 1) ++subscriptions_;
        if (first == 0) --subscriptions_;
      }
    }
    for (int i = 0; i < 10000; ++i) {
      auto r = transport::TryReceive(pull_);
      if (!r.ok()) {
        if (r.status().code() == StatusCode::kDataLoss) {
          (void)sequencer_.AddMessage("\xff", MonotonicNanos(), &ready);
          continue;
        }
        return r.status().WithContext("sequencer receive");
      }
      if (!r->has_value()) break;
      if ((*r)->topic == kDropNoticeTopic) {
        (void)sequencer_.AddDropNoticeMessage((*r)->bytes(), MonotonicNanos(), &ready);
      } else {
        (void)sequencer_.AddMessage((*r)->bytes(), MonotonicNanos(), &ready);
      }
    }
    sequencer_.Poll(MonotonicNanos(), &ready);
    Publish(ready);
    {
      std::lock_guard<std::mutex> lock(mu_);
      snapshot_ = sequencer_.summary();
    }
    if (ticker.Due()) log->info("sequencer: {}; publish errors {}", sequencer_.summary().ToString(), publish_errors_);
  }
  sequencer_.Flush(MonotonicNanos(), &ready);
  Publish(ready);
  {
    std::lock_guard<std::mutex> lock(mu_);
    snapshot_ = sequencer_.summary();
  }
  log->info("sequencer: stopped; {}", sequencer_.summary().ToString());
  return Status::Ok();
}

// --- all roles ---------------------------------------------------------------------

Status RunRecon(const StudioConfig& config, const ReconOptions& options, ReconRole role,
                const std::vector<CameraCalibration>& cameras, const std::atomic<bool>& stop) {
  HC_RETURN_IF_ERROR(options.Validate());
  const LoopOptions loop{100, options.summary_interval_s};
  std::unique_ptr<SequencerDaemon> sequencer;
  std::unique_ptr<AssemblerDaemon> assembler;
  std::vector<std::unique_ptr<WorkerDaemon>> workers;
  const bool all = role == ReconRole::kAll;
  std::string pull_for_workers = config.endpoints.assembler_push;
  std::string push_for_workers = config.endpoints.sequencer_pull;
  if (all || role == ReconRole::kSequencer) {
    HC_ASSIGN_OR_RETURN(sequencer, SequencerDaemon::Create({options.sequencer, config.endpoints.sequencer_pull,
                                                            config.endpoints.mesh_pub, config.security, loop}));
    // Inside one process the workers connect to what was actually bound.
    push_for_workers = ">" + sequencer->pull_address();
  }
  if (all || role == ReconRole::kAssembler) {
    AssemblerDaemon::Options a;
    a.assembler = options.assembler;
    a.capture_endpoint = config.endpoints.capture_pub;
    a.push_endpoint = config.endpoints.assembler_push;
    a.push_hwm = options.push_hwm;
    a.push_queue = options.push_queue;
    a.security = config.security;
    a.loop = loop;
    HC_ASSIGN_OR_RETURN(assembler, AssemblerDaemon::Create(a));
    pull_for_workers = ">" + assembler->push_address();
  }
  if (all || role == ReconRole::kWorker) {
    for (int i = 0; i < options.workers; ++i) {
      WorkerDaemon::Options w;
      w.worker = options.worker;
      w.cameras = cameras;
      w.pull_endpoint = pull_for_workers;
      w.push_endpoint = push_for_workers;
      w.queue = options.worker_queue;
      w.security = config.security;
      w.loop = loop;
      w.name = "worker" + std::to_string(i);
      HC_ASSIGN_OR_RETURN(auto d, WorkerDaemon::Create(w));
      workers.push_back(std::move(d));
    }
  }
  // Each role runs on its own thread; one failing role stops the others (a
  // half-running pipeline helps nobody).
  std::atomic<bool> halt{false};
  std::atomic<bool> failed{false};
  std::mutex mu;
  Status first_error;
  std::vector<std::thread> threads;
  auto start = [&](auto* daemon) {
    threads.emplace_back([&, daemon] {
      Status s = daemon->Run(halt);
      if (!s.ok()) {
        Log("recon")->error("recon: {}", s.ToString());
        std::lock_guard<std::mutex> lock(mu);
        if (first_error.ok()) first_error = s;
        failed = true;
      }
    });
  };
  if (sequencer) start(sequencer.get());
  for (auto& w : workers) start(w.get());
  if (assembler) start(assembler.get());
  // Signal handlers only set `stop`; look at it a few times a second.
  while (!stop.load() && !failed.load()) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  halt = true;
  for (auto& t : threads) t.join();
  return first_error;
}

}  // namespace hullcast::recon
