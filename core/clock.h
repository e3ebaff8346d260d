// Clocks: monotonic for latencies and deadlines, wall for timestamps that cross
// hosts (per-stage timestamps in MeshFrame are wall-clock nanoseconds since the
// Unix epoch, so a client on another host can compare them under NTP/PTP).
#pragma once

#include <chrono>
#include <cstdint>

namespace hullcast {

inline int64_t MonotonicNanos() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch()).count();
}
inline int64_t WallNanos() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch()).count();
}

// A deadline on the monotonic clock, for polling loops (tests never sleep for a
// fixed time; they poll until a condition holds or the deadline passes).
class Deadline {
 public:
  explicit Deadline(std::chrono::nanoseconds budget) : end_(MonotonicNanos() + budget.count()) {}
  bool Expired() const { return MonotonicNanos() >= end_; }
  std::chrono::nanoseconds Remaining() const {
    const int64_t r = end_ - MonotonicNanos();
    return std::chrono::nanoseconds(r > 0 ? r : 0);
  }

 private:
  int64_t end_;
};

class Stopwatch {
 public:
  Stopwatch() : start_(MonotonicNanos()) {}
  void Reset() { start_ = MonotonicNanos(); }
  double ElapsedMs() const { return (MonotonicNanos() - start_) * 1e-6; }

 private:
  int64_t start_;
};

}  // namespace hullcast
