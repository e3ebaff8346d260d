#include "recon/assembler_dispatch.h"

#include <charconv>
#include <stdexcept>

namespace hullcast::recon {

std::string FormatWorkerReport(const WorkerReport& report) {
  return std::to_string(report.finished) + " " + std::to_string(report.capacity);
}

Result<WorkerReport> ParseWorkerReport(std::string_view payload) {
  WorkerReport r;
  const char* p = payload.data();
  const char* end = p + payload.size();
  auto a = std::from_chars(p, end, r.finished);
  if (a.ec != std::errc() || a.ptr == end || *a.ptr != ' ') {
    return InvalidArgumentError("worker report: expected '<finished> <capacity>'");
  }
  uint64_t capacity = 0;
  auto b = std::from_chars(a.ptr + 1, end, capacity);
  if (b.ec != std::errc() || b.ptr != end) return InvalidArgumentError("worker report: expected '<finished> <capacity>'");
  if (capacity < 1 || capacity > 1024) {
    return InvalidArgumentError("worker report: capacity " + std::to_string(capacity) + " is not in 1..1024");
  }
  r.capacity = static_cast<uint32_t>(capacity);
  return r;
}

Status DispatchOptions::Validate() const {
  if (forget_after_ns <= 0) return InvalidArgumentError("dispatch: forget_after must be positive");
  if (max_workers == 0) return InvalidArgumentError("dispatch: max_workers must be at least 1");
  return Status::Ok();
}

WorkerDispatch::WorkerDispatch(DispatchOptions options) : options_(options) {
  if (Status s = options_.Validate(); !s.ok()) throw std::invalid_argument(s.ToString());
}

void WorkerDispatch::OnReport(const std::string& identity, const WorkerReport& report, int64_t now_ns) {
  auto it = workers_.find(identity);
  if (it == workers_.end()) {
    if (workers_.size() >= options_.max_workers) Expire(now_ns);
    if (workers_.size() >= options_.max_workers) return;  // flood: keep the known ones
    // New to this assembler (a new worker, or this assembler restarted):
    // nothing of ours is in flight to it.
    Worker w;
    w.sent = report.finished;
    it = workers_.emplace(identity, w).first;
  }
  Worker& w = it->second;
  // Reports arrive in order on one connection; a count that goes back means
  // the worker restarted behind the same identity: resynchronise.
  if (report.finished < w.finished) w.sent = report.finished;
  w.finished = report.finished;
  if (w.sent < w.finished) w.sent = w.finished;
  w.capacity = report.capacity;
  w.heard_ns = now_ns;
}

std::optional<std::string> WorkerDispatch::Pick() const {
  const std::string* best = nullptr;
  const Worker* bw = nullptr;
  for (const auto& [id, w] : workers_) {
    if (w.in_flight() >= w.capacity) continue;
    if (!bw || w.in_flight() < bw->in_flight() ||
        (w.in_flight() == bw->in_flight() && w.last_sent_ns < bw->last_sent_ns)) {
      best = &id;
      bw = &w;
    }
  }
  if (!best) return std::nullopt;
  return *best;
}

void WorkerDispatch::OnSent(const std::string& identity, int64_t now_ns) {
  auto it = workers_.find(identity);
  if (it == workers_.end()) return;
  ++it->second.sent;
  it->second.last_sent_ns = now_ns;
}

void WorkerDispatch::Remove(const std::string& identity) { workers_.erase(identity); }

size_t WorkerDispatch::Expire(int64_t now_ns) {
  size_t n = 0;
  for (auto it = workers_.begin(); it != workers_.end();) {
    if (now_ns - it->second.heard_ns > options_.forget_after_ns) {
      it = workers_.erase(it);
      ++n;
    } else {
      ++it;
    }
  }
  return n;
}

uint64_t WorkerDispatch::InFlight(const std::string& identity) const {
  auto it = workers_.find(identity);
  return it == workers_.end() ? 0 : it->second.in_flight();
}

size_t WorkerDispatch::FreeSlots() const {
  size_t n = 0;
  for (const auto& [id, w] : workers_) n += w.in_flight() < w.capacity ? w.capacity - w.in_flight() : 0;
  return n;
}

}  // namespace hullcast::recon
