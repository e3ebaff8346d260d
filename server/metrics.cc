#include "server/metrics.h"

#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <stdexcept>

namespace hullcast::server {
namespace {

void AtomicAdd(std::atomic<double>& a, double d) {
  double cur = a.load(std::memory_order_relaxed);
  while (!a.compare_exchange_weak(cur, cur + d, std::memory_order_relaxed)) {
  }
}

std::string LabelText(const Labels& labels, const std::string& extra_key = {}, const std::string& extra_value = {}) {
  if (labels.empty() && extra_key.empty()) return {};
  std::string out = "{";
  bool first = true;
  for (const auto& [k, v] : labels) {
    if (!first) out += ',';
    first = false;
    out += k + "=\"" + EscapeLabelValue(v) + "\"";
  }
  if (!extra_key.empty()) {
    if (!first) out += ',';
    out += extra_key + "=\"" + EscapeLabelValue(extra_value) + "\"";
  }
  return out + "}";
}

const char* TypeName(int t) { return t == 0 ? "counter" : t == 1 ? "gauge" : "histogram"; }

}  // namespace

void Gauge::Add(double d) { AtomicAdd(value_, d); }

Histogram::Histogram(std::vector<double> upper_bounds)
    : bounds_(std::move(upper_bounds)), counts_(new std::atomic<uint64_t>[bounds_.size() + 1]) {
  for (size_t i = 1; i < bounds_.size(); ++i)
    if (!(bounds_[i] > bounds_[i - 1])) throw std::logic_error("histogram bounds must increase");
  for (size_t i = 0; i <= bounds_.size(); ++i) counts_[i].store(0);
}

void Histogram::Observe(double v) {
  size_t i = 0;
  while (i < bounds_.size() && v > bounds_[i]) ++i;  // le: v <= bound falls in the bucket
  counts_[i].fetch_add(1, std::memory_order_relaxed);
  count_.fetch_add(1, std::memory_order_relaxed);
  AtomicAdd(sum_, v);
}

std::vector<double> LatencyBucketsSeconds() {
  return {0.0005, 0.001, 0.002, 0.005, 0.01, 0.02, 0.03, 0.04, 0.05, 0.06, 0.08, 0.1, 0.15, 0.2, 0.3, 0.5, 1.0};
}

void RateMeter::Expire(int64_t now) {
  while (!ticks_.empty() && ticks_.front() <= now - window_ns_) ticks_.pop_front();
}
void RateMeter::Tick(int64_t now) {
  std::lock_guard lock(mutex_);
  ticks_.push_back(now);
  Expire(now);
}
double RateMeter::Rate(int64_t now) {
  std::lock_guard lock(mutex_);
  Expire(now);
  return ticks_.size() * 1e9 / static_cast<double>(window_ns_);
}

MetricsRegistry::Series* MetricsRegistry::Find(const std::string& name, const std::string& help, Type type,
                                               const Labels& labels) {
  auto [it, inserted] = families_.try_emplace(name, Family{type, help, {}});
  if (!inserted && it->second.type != type)
    throw std::logic_error("metric '" + name + "' registered with two types");
  for (auto& s : it->second.series)
    if (s->labels == labels) return s.get();
  it->second.series.push_back(std::make_unique<Series>());
  it->second.series.back()->labels = labels;
  return it->second.series.back().get();
}

Counter* MetricsRegistry::GetCounter(const std::string& name, const std::string& help, const Labels& labels) {
  std::lock_guard lock(mutex_);
  Series* s = Find(name, help, Type::kCounter, labels);
  if (!s->counter) s->counter = std::make_unique<Counter>();
  return s->counter.get();
}

Gauge* MetricsRegistry::GetGauge(const std::string& name, const std::string& help, const Labels& labels) {
  std::lock_guard lock(mutex_);
  Series* s = Find(name, help, Type::kGauge, labels);
  if (!s->gauge && !s->callback) s->gauge = std::make_unique<Gauge>();
  if (!s->gauge) throw std::logic_error("metric '" + name + "' is a callback gauge");
  return s->gauge.get();
}

Histogram* MetricsRegistry::GetHistogram(const std::string& name, const std::string& help, const Labels& labels,
                                         std::vector<double> upper_bounds) {
  std::lock_guard lock(mutex_);
  Series* s = Find(name, help, Type::kHistogram, labels);
  if (!s->histogram) s->histogram = std::make_unique<Histogram>(std::move(upper_bounds));
  return s->histogram.get();
}

void MetricsRegistry::AddCallbackGauge(const std::string& name, const std::string& help, const Labels& labels,
                                       std::function<double()> read) {
  std::lock_guard lock(mutex_);
  Series* s = Find(name, help, Type::kGauge, labels);
  s->gauge.reset();
  s->callback = std::move(read);
}

std::string MetricsRegistry::Render() const {
  std::lock_guard lock(mutex_);
  std::string out;
  for (const auto& [name, family] : families_) {
    out += "# HELP " + name + " " + family.help + "\n";
    out += "# TYPE " + name + " " + TypeName(static_cast<int>(family.type)) + "\n";
    for (const auto& s : family.series) {
      if (s->counter) {
        out += name + LabelText(s->labels) + " " + std::to_string(s->counter->value()) + "\n";
      } else if (s->gauge || s->callback) {
        const double v = s->gauge ? s->gauge->value() : s->callback();
        out += name + LabelText(s->labels) + " " + FormatSampleValue(v) + "\n";
      } else if (s->histogram) {
        const Histogram& h = *s->histogram;
        uint64_t cumulative = 0;
        for (size_t i = 0; i <= h.upper_bounds().size(); ++i) {
          cumulative += h.bucket(i);
          const std::string le = i < h.upper_bounds().size() ? FormatSampleValue(h.upper_bounds()[i]) : "+Inf";
          out += name + "_bucket" + LabelText(s->labels, "le", le) + " " + std::to_string(cumulative) + "\n";
        }
        out += name + "_sum" + LabelText(s->labels) + " " + FormatSampleValue(h.sum()) + "\n";
        out += name + "_count" + LabelText(s->labels) + " " + std::to_string(h.count()) + "\n";
      }
    }
  }
  return out;
}

std::string EscapeLabelValue(const std::string& value) {
  std::string out;
  for (char c : value) {
    if (c == '\\') out += "\\\\";
    else if (c == '"') out += "\\\"";
    else if (c == '\n') out += "\\n";
    else out += c;
  }
  return out;
}

std::string FormatSampleValue(double v) {
  if (std::isnan(v)) return "NaN";
  if (std::isinf(v)) return v > 0 ? "+Inf" : "-Inf";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  // Prefer the shortest representation that round-trips.
  for (int p = 1; p <= 17; ++p) {
    char shorter[32];
    std::snprintf(shorter, sizeof shorter, "%.*g", p, v);
    if (std::strtod(shorter, nullptr) == v) return shorter;
  }
  return buf;
}

}  // namespace hullcast::server
