// The live recon roles on their sockets (DESIGN.md §2): the socket edge of
// recon/assembler.h, recon/worker.h and recon/sequencer.h.
//
//   capture PUB (binds capture_pub) ──SUB (connects)── assembler ──ROUTER (binds assembler_push)──┐
//   ┌───────────── workers: DEALER (connect assembler_push) → EPVH → PUSH (connect sequencer_pull)
//   └──PULL (binds sequencer_pull)── sequencer ──XPUB (binds mesh_pub, topic "mesh")──▶ tracking, server
//
// Who binds: the capture daemon binds capture_pub (capture/capture_daemon.cc)
// and the assembler's SUB connects to it; the assembler's ROUTER and the
// sequencer's PULL and PUB are the fixed points of the pipeline, so they
// bind, and any number of workers on any host connect to them. Every
// endpoint accepts the "@" (bind) / ">" (connect) prefixes of
// core/transport.h to override this (e.g. "@tcp://*:7100" to let several
// capture hosts connect their PUBs to one assembler).
//
// Live-stream queues are bounded and drop the oldest (core/transport.h).
// Assembler → workers is least-loaded, not round-robin (recon/
// assembler_dispatch.h): the assembler binds a ROUTER, each worker connects a
// DEALER and reports "<finished> <capacity>" after every frame and, while
// idle, every poll interval; a ViewSet goes to the worker with the fewest
// ViewSets in flight that has a free slot, and waits in the assembler
// (`push_queue`, drop-oldest, counted) while every worker is busy. So no
// ViewSet sits behind a busy worker while another is idle, and none waits in
// a hidden TCP backlog. The sequencer publishes with a plain PUB fan-out (an
// XPUB, so it can count subscriptions): ZeroMQ drops per slow subscriber and
// subscribers use LiveReceiver for drop-oldest.
//
// With CURVE keys in the studio config (security:), binding sockets are CURVE
// servers and connecting sockets clients (DESIGN.md §2).
#pragma once

#include <atomic>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "core/calibration_io.h"
#include "core/config.h"
#include "core/status.h"
#include "core/transport.h"
#include "recon/assembler.h"
#include "recon/assembler_dispatch.h"
#include "recon/sequencer.h"
#include "recon/worker.h"

namespace hullcast::recon {

// Worker → sequencer topics: a built MeshFrame goes under "mesh"; a ViewSet a
// worker took and built nothing from (stale, failed) gives a drop notice, a
// MeshFrame without geometry, under kDropNoticeTopic, so the sequencer does
// not hold later frames waiting for it (recon/sequencer.h "Drop notices").
inline constexpr const char* kDropNoticeTopic = "dropped";

// The studio config's `recon:` section. Every key is optional:
//
//   recon:
//     workers: 2               # worker threads of `hullcast recon --role worker|all`
//     min_cameras: 6           # fewest views of a partial frame (0 = all cameras)
//     deadline_ms: 60          # default 1.5 frame periods of frame_rate; the cap of the adaptive one
//     adaptive_deadline: true  # wait ~1.25x the recent p95 arrival spread of a frame's views instead (assembler.h)
//     absent_after_frames: 0   # a camera this many frames behind is not waited for (0 = off; assembler.h)
//     max_frames_in_flight: 8
//     reorder_window: 8
//     max_wait_ms: 250         # longest sequencer wait for a missing frame
//     adaptive_wait: true      # wait ~2x the recent worker-pool time from assembly instead (sequencer.h)
//     worker_queue: 1          # ViewSets a worker holds at most (the one it builds + waiting ones)
//     max_age_ms: 1000         # older ViewSets are dropped unbuilt (stale); default 25 frame periods, 0 = never
//     push_hwm: 2              # assembler → worker pipe high-water mark (per worker)
//     push_queue: 4            # ViewSets waiting in the assembler while every worker is busy
//     calibration: ""          # studio calibration file; default: the top-level `calibration`
//     summary_interval_s: 10   # period of the summary log lines (0 = none)
//     epvh_parallel: true      # oneTBB inside a frame (EPVH and the colour pass)
//     colour, encoding, draco_position_bits, draco_speed: the worker's keys (recon/worker.h)
struct ReconOptions {
  int workers = 2;
  AssemblerOptions assembler;
  SequencerOptions sequencer;
  WorkerOptions worker;
  // One: a worker asks for the next ViewSet when it has finished the last,
  // so the assembler can give it to whichever worker frees up first (more
  // only pays across hosts, to hide the round trip).
  size_t worker_queue = 1;
  int push_hwm = 2;
  size_t push_queue = 4;
  std::string calibration;
  double summary_interval_s = 10;

  // Defaults above, the camera ids of the config as the expected cameras,
  // and the section's keys; errors name the key.
  static Result<ReconOptions> FromConfig(const StudioConfig& config);
  Status Validate() const;
};

// Cameras for the workers from the calibration file named by the options or
// the config. NotFound when neither names one (the caller may then take the
// cameras from another source, e.g. the simulator).
Result<std::vector<CameraCalibration>> LoadReconCalibration(const StudioConfig& config, const ReconOptions& options);

// CURVE options by attach direction: transport::CurveFor (core/transport.h).

// Shared by the daemons: the loop runs until `stop` becomes true, waking at
// least every `poll_ms` to look at it.
struct LoopOptions {
  int poll_ms = 100;
  double summary_interval_s = 10;
};

class AssemblerDaemon {
 public:
  struct Options {
    AssemblerOptions assembler;
    DispatchOptions dispatch;
    std::string capture_endpoint;  // default: connect (the capture daemon binds)
    std::string push_endpoint;     // default: bind (ROUTER; workers connect DEALERs)
    int push_hwm = 2;
    size_t push_queue = 4;         // ViewSets waiting while every worker is busy (drop-oldest)
    SecurityConfig security;
    LoopOptions loop;
  };
  static Result<std::unique_ptr<AssemblerDaemon>> Create(const Options& options);
  // Addresses actually bound (resolved ports), or the connect address.
  const std::string& capture_address() const { return capture_address_; }
  const std::string& push_address() const { return push_address_; }
  // Runs the loop (the thread that calls it owns the sockets from then on).
  Status Run(const std::atomic<bool>& stop);
  AssemblerSummary Snapshot() const;
  uint64_t push_dropped() const { return push_dropped_.load(); }  // dropped waiting for a worker
  uint64_t sent() const { return sent_.load(); }                  // ViewSets handed to workers
  size_t workers() const { return workers_.load(); }              // workers known now

 private:
  void Enqueue(std::vector<v1::ViewSet>& sets);
  AssemblerDaemon(const Options& o, zmq::socket_t sub, zmq::socket_t router);
  void ReadReports(int64_t now_ns);
  void Dispatch(int64_t now_ns);
  Options options_;
  zmq::socket_t sub_, router_;
  Assembler assembler_;
  WorkerDispatch dispatch_;
  std::deque<v1::ViewSet> pending_;
  // The last ViewSet handed to a worker: the next one names it as its
  // previous_frame_id, so frames dropped here while every worker was busy
  // are not waited for by the sequencer either.
  std::optional<uint64_t> last_sent_;
  std::string capture_address_, push_address_;
  mutable std::mutex mu_;
  AssemblerSummary snapshot_;
  std::atomic<uint64_t> push_dropped_{0}, sent_{0};
  std::atomic<size_t> workers_{0};
  uint64_t send_errors_ = 0, bad_reports_ = 0;
};

class WorkerDaemon {
 public:
  struct Options {
    WorkerOptions worker;
    std::vector<CameraCalibration> cameras;
    std::string pull_endpoint;  // the assembler's ROUTER; default: connect
    std::string push_endpoint;  // default: connect
    size_t queue = 1;           // ViewSets held at most (reported as the capacity)
    SecurityConfig security;
    LoopOptions loop;
    std::string name = "worker";  // in log lines
  };
  static Result<std::unique_ptr<WorkerDaemon>> Create(const Options& options);
  Status Run(const std::atomic<bool>& stop);
  WorkerSummary Snapshot() const;

 private:
  WorkerDaemon(const Options& o, Worker worker, zmq::socket_t dealer, zmq::socket_t push);
  void Report();
  Options options_;
  Worker worker_;
  zmq::socket_t dealer_;
  transport::LiveSender push_;
  uint64_t finished_ = 0;  // ViewSets taken off the socket (built, stale or bad)
  uint64_t drop_notices_ = 0;  // sent to the sequencer for frames built into nothing
  mutable std::mutex mu_;
  WorkerSummary snapshot_;
};

class SequencerDaemon {
 public:
  struct Options {
    SequencerOptions sequencer;
    std::string pull_endpoint;  // default: bind
    std::string pub_endpoint;   // default: bind
    SecurityConfig security;
    LoopOptions loop;
  };
  static Result<std::unique_ptr<SequencerDaemon>> Create(const Options& options);
  const std::string& pull_address() const { return pull_address_; }
  const std::string& pub_address() const { return pub_address_; }
  Status Run(const std::atomic<bool>& stop);
  SequencerSummary Snapshot() const;
  // Topics subscribed on the mesh PUB (ZeroMQ forwards each distinct
  // subscription once): lets a caller wait until a subscriber is connected.
  int subscriptions() const { return subscriptions_.load(); }

 private:
  SequencerDaemon(const Options& o, zmq::socket_t pull, zmq::socket_t pub);
  void Publish(std::vector<v1::MeshFrame>& frames);
  Options options_;
  zmq::socket_t pull_, pub_;
  Sequencer sequencer_;
  std::string pull_address_, pub_address_;
  mutable std::mutex mu_;
  SequencerSummary snapshot_;
  std::atomic<int> subscriptions_{0};
  uint64_t publish_errors_ = 0;
};

enum class ReconRole { kAssembler, kWorker, kSequencer, kAll };
Result<ReconRole> ParseReconRole(const std::string& name);

// Runs `role` (all = sequencer, assembler and `workers` workers as threads of
// this process) from the config until `stop` is set. `cameras` is needed for
// worker and all. Returns the first daemon error, OK on a clean stop.
Status RunRecon(const StudioConfig& config, const ReconOptions& options, ReconRole role,
                const std::vector<CameraCalibration>& cameras, const std::atomic<bool>& stop);

}  // namespace hullcast::recon
