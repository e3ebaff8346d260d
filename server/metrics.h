// Prometheus metrics of the gateway (issue 6: per-stream fps, latency
// histograms, drops, queue depths, clients), rendered in the Prometheus text
// exposition format 0.0.4 at GET /metrics. Hand-written because Debian 12 has
// no prometheus-cpp package; the format is small (HELP/TYPE lines, one sample
// per line, cumulative histogram buckets with le labels).
//
// Thread-safety: registration takes a mutex and returns stable pointers;
// updates are lock-free atomics, so the ZeroMQ thread and the WebSocket
// strands update them without contention; Render takes the mutex.
#pragma once

#include <atomic>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

namespace hullcast::server {

using Labels = std::vector<std::pair<std::string, std::string>>;

class Counter {
 public:
  void Add(uint64_t n = 1) { value_.fetch_add(n, std::memory_order_relaxed); }
  uint64_t value() const { return value_.load(std::memory_order_relaxed); }

 private:
  std::atomic<uint64_t> value_{0};
};

class Gauge {
 public:
  void Set(double v) { value_.store(v, std::memory_order_relaxed); }
  void Add(double d);
  double value() const { return value_.load(std::memory_order_relaxed); }

 private:
  std::atomic<double> value_{0};
};

class Histogram {
 public:
  // `upper_bounds` strictly increasing; +Inf is implicit.
  explicit Histogram(std::vector<double> upper_bounds);
  void Observe(double v);
  const std::vector<double>& upper_bounds() const { return bounds_; }
  // Non-cumulative count of bucket i (i == bounds.size() is the +Inf bucket).
  uint64_t bucket(size_t i) const { return counts_[i].load(std::memory_order_relaxed); }
  uint64_t count() const { return count_.load(std::memory_order_relaxed); }
  double sum() const { return sum_.load(std::memory_order_relaxed); }

 private:
  std::vector<double> bounds_;
  std::unique_ptr<std::atomic<uint64_t>[]> counts_;
  std::atomic<uint64_t> count_{0};
  std::atomic<double> sum_{0};
};

// Latency buckets in seconds, 0.5 ms .. 1 s: the range between one loopback
// hop and a stage that has fallen far behind.
std::vector<double> LatencyBucketsSeconds();

// Frames per second over a sliding window (default 2 s): robust to one late
// frame, responsive to a stream that stops (decays to 0 within the window).
class RateMeter {
 public:
  explicit RateMeter(int64_t window_ns = 2'000'000'000) : window_ns_(window_ns) {}
  void Tick(int64_t mono_ns);
  double Rate(int64_t mono_ns);  // events per second in the window ending now

 private:
  void Expire(int64_t mono_ns);
  std::mutex mutex_;
  int64_t window_ns_;
  std::deque<int64_t> ticks_;
};

class MetricsRegistry {
 public:
  // Same name + labels → the same object. A name keeps the type and help of
  // its first registration; registering it with another type throws
  // std::logic_error (a programming error).
  Counter* GetCounter(const std::string& name, const std::string& help, const Labels& labels = {});
  Gauge* GetGauge(const std::string& name, const std::string& help, const Labels& labels = {});
  Histogram* GetHistogram(const std::string& name, const std::string& help, const Labels& labels,
                          std::vector<double> upper_bounds);
  // A gauge evaluated at render time (fps, client count, queue depths).
  void AddCallbackGauge(const std::string& name, const std::string& help, const Labels& labels,
                        std::function<double()> read);

  // The text exposition format, families in name order.
  std::string Render() const;

 private:
  enum class Type { kCounter, kGauge, kHistogram };
  struct Series {
    Labels labels;
    std::unique_ptr<Counter> counter;
    std::unique_ptr<Gauge> gauge;
    std::unique_ptr<Histogram> histogram;
    std::function<double()> callback;
  };
  struct Family {
    Type type;
    std::string help;
    std::vector<std::unique_ptr<Series>> series;
  };
  Series* Find(const std::string& name, const std::string& help, Type type, const Labels& labels);

  mutable std::mutex mutex_;
  std::map<std::string, Family> families_;
};

// Label values escaped per the exposition format (backslash, quote, newline).
std::string EscapeLabelValue(const std::string& value);
// A sample value as Prometheus prints it ("+Inf", "NaN", shortest round-trip).
std::string FormatSampleValue(double v);

}  // namespace hullcast::server
