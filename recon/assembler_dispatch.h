// Least-loaded dispatch of ViewSets to the worker pool (the assembler's side
// of DESIGN.md §2 "assembler → workers").
//
// Why not PUSH/PULL: a PUSH socket deals messages round-robin over every
// connected worker whose pipe is not full, whatever that worker is doing, and
// the pipe (send HWM + receive HWM + the TCP buffers in between) holds several
// ViewSets. So a frame was regularly queued behind a worker still building
// the previous one while the other worker sat idle; on the shared 2-core
// machine, where one EPVH frame can take longer than a frame period, that
// queueing was a large part of the p99 (issue 6, acceptance 7).
//
// Instead the workers ask for work (the "load-balancing broker" of the ZeroMQ
// guide): each worker (DEALER) reports how many ViewSets it has finished and
// how many it holds at most (`capacity`, 1 by default: the one it builds);
// the assembler (ROUTER) sends the next ViewSet to the worker with the fewest
// ViewSets in flight that still has a free slot, ties to the one that got its
// last ViewSet longest ago. In flight = sent by this assembler − reported
// finished, so a report that crossed a ViewSet on the wire is still counted
// right, and a restarted assembler (sent = 0) resynchronises on the first
// report. A worker reports after every frame and, while idle, every poll
// interval (a heartbeat): a worker not heard from for `forget_after_ns` is
// forgotten (killed, or its host gone), and one whose connection ZeroMQ has
// already dropped is removed at the first send (ROUTER_MANDATORY).
//
// Pure bookkeeping: identities are opaque bytes (ZeroMQ routing ids), time is
// passed in; the sockets live in recon/recon_daemon.cc.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>

#include "core/status.h"

namespace hullcast::recon {

// A worker's report, carried as the payload of a "ready" message: two decimal
// numbers, "<finished> <capacity>" (finished = ViewSets done or dropped since
// the worker started; capacity >= 1).
struct WorkerReport {
  uint64_t finished = 0;
  uint32_t capacity = 1;
};
inline constexpr const char* kWorkerReportTopic = "ready";
std::string FormatWorkerReport(const WorkerReport& report);
// InvalidArgument for anything but two non-negative numbers with capacity in 1..1024.
Result<WorkerReport> ParseWorkerReport(std::string_view payload);

struct DispatchOptions {
  // A worker not heard from for this long is forgotten. Default 2 s: twenty
  // idle heartbeats (100 ms), and long enough for a busy worker's frame on a
  // loaded machine; a busy worker is not picked anyway, and its next report
  // registers it again.
  int64_t forget_after_ns = 2'000'000'000;
  // Workers tracked at most (bounded memory against a flood of identities).
  size_t max_workers = 1024;
  Status Validate() const;
};

class WorkerDispatch {
 public:
  explicit WorkerDispatch(DispatchOptions options = {});

  // A report from `identity` at `now_ns` (registers an unknown worker).
  void OnReport(const std::string& identity, const WorkerReport& report, int64_t now_ns);
  // The worker for the next ViewSet (see the top), nullopt when none has a
  // free slot.
  std::optional<std::string> Pick() const;
  // A ViewSet went to `identity`.
  void OnSent(const std::string& identity, int64_t now_ns);
  // ZeroMQ has no route to it any more (disconnected).
  void Remove(const std::string& identity);
  // Forgets workers not heard from for forget_after_ns; returns how many.
  size_t Expire(int64_t now_ns);

  size_t workers() const { return workers_.size(); }
  // ViewSets in flight to `identity` (0 when unknown).
  uint64_t InFlight(const std::string& identity) const;
  // Free slots over all workers.
  size_t FreeSlots() const;

 private:
  struct Worker {
    uint64_t sent = 0;      // ViewSets this assembler sent, on the worker's count
    uint64_t finished = 0;  // latest report
    uint32_t capacity = 1;
    int64_t heard_ns = 0;
    int64_t last_sent_ns = 0;
    uint64_t in_flight() const { return sent > finished ? sent - finished : 0; }
  };
  DispatchOptions options_;
  std::map<std::string, Worker> workers_;
};

}  // namespace hullcast::recon
