#include "simulator/fault.h"

#include <algorithm>
#include <cmath>
#include <set>

#include "core/config.h"
#include "simulator/studio.h"

namespace hullcast::sim {
namespace {

std::string Repr(const YAML::Node& n) {
  if (!n.IsDefined() || n.IsNull()) return "null";
  if (n.IsScalar()) return "'" + n.Scalar() + "'";
  YAML::Emitter e;
  e << YAML::Flow << n;
  return e.c_str();
}

template <typename T>
Status Read(const YAML::Node& map, const std::string& key, const std::string& where, T* out) {
  const YAML::Node n = map[key];
  if (!n.IsDefined() || n.IsNull()) return Status::Ok();
  if (!n.IsScalar()) return InvalidArgumentError(where + "." + key + ": expected a scalar, got " + Repr(n));
  try {
    *out = n.as<T>();
  } catch (const YAML::Exception&) {
    return InvalidArgumentError(where + "." + key + ": cannot read " + Repr(n));
  }
  return Status::Ok();
}

// SplitMix64 (Steele, Lea & Flood 2014): a bijective, well-mixed hash, so each
// (seed, stream, camera, index) gets an independent uniform without any state.
uint64_t Mix(uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

}  // namespace

const char* OutageModeName(OutageMode mode) { return mode == OutageMode::kLink ? "link" : "power_cycle"; }

Result<OutageMode> ParseOutageMode(const std::string& name) {
  if (name == "link") return OutageMode::kLink;
  if (name == "power_cycle") return OutageMode::kPowerCycle;
  return InvalidArgumentError("outage mode '" + name + "' is not one of link, power_cycle");
}

Status FaultOptions::Validate(int num_cameras) const {
  if (!(drop_rate >= 0.0 && drop_rate <= 1.0)) {
    return InvalidArgumentError("faults.drop_rate: " + std::to_string(drop_rate) + " is not in [0, 1]");
  }
  if (!(timestamp_jitter_us >= 0.0) || !std::isfinite(timestamp_jitter_us)) {
    return InvalidArgumentError("faults.timestamp_jitter_us: must be a finite value >= 0");
  }
  for (size_t i = 0; i < outages.size(); ++i) {
    const auto& o = outages[i];
    const std::string w = "faults.outages[" + std::to_string(i) + "]";
    if (o.camera < 0 || (num_cameras >= 0 && o.camera >= num_cameras)) {
      return InvalidArgumentError(w + ".camera: " + std::to_string(o.camera) + " is not a camera index" +
                                  (num_cameras >= 0 ? " (0.." + std::to_string(num_cameras - 1) + ")" : ""));
    }
    if (!(o.at_s >= 0.0) || !std::isfinite(o.at_s)) return InvalidArgumentError(w + ".at_s: must be >= 0");
    if (!(o.duration_s > 0.0) || !std::isfinite(o.duration_s)) {
      return InvalidArgumentError(w + ".duration_s: must be > 0");
    }
  }
  // Two outages of one camera must not overlap: the camera is either there or not.
  for (size_t i = 0; i < outages.size(); ++i) {
    for (size_t j = i + 1; j < outages.size(); ++j) {
      const auto &a = outages[i], &b = outages[j];
      if (a.camera == b.camera && a.at_s < b.at_s + b.duration_s && b.at_s < a.at_s + a.duration_s) {
        return InvalidArgumentError("faults.outages[" + std::to_string(i) + "] and [" + std::to_string(j) +
                                    "]: overlapping outages of camera " + std::to_string(a.camera));
      }
    }
  }
  if (flicker && !(*flicker >= 0.0 && *flicker <= 1.0)) {
    return InvalidArgumentError("faults.flicker: must be in [0, 1]");
  }
  if (shadow_strength && !(*shadow_strength >= 0.0 && *shadow_strength <= 1.0)) {
    return InvalidArgumentError("faults.shadow_strength: must be in [0, 1]");
  }
  return Status::Ok();
}

Result<FaultOptions> FaultOptions::FromYaml(const YAML::Node& sim_section, const std::string& where) {
  FaultOptions f;
  if (!sim_section.IsDefined() || sim_section.IsNull() || !sim_section.IsMap()) return f;
  const YAML::Node node = sim_section["faults"];
  const std::string w = where + ": sim.faults";
  if (!node.IsDefined() || node.IsNull()) return f;
  if (!node.IsMap()) return InvalidArgumentError(w + ": expected a map, got " + Repr(node));
  HC_RETURN_IF_ERROR(CheckKnownKeys(node, {"seed", "drop_rate", "timestamp_jitter_us", "outages", "flicker",
                                      "shadow_strength"}, w));
  HC_RETURN_IF_ERROR(Read(node, "seed", w, &f.seed));
  HC_RETURN_IF_ERROR(Read(node, "drop_rate", w, &f.drop_rate));
  HC_RETURN_IF_ERROR(Read(node, "timestamp_jitter_us", w, &f.timestamp_jitter_us));
  for (const char* key : {"flicker", "shadow_strength"}) {
    if (node[key].IsDefined() && !node[key].IsNull()) {
      double v = 0;
      HC_RETURN_IF_ERROR(Read(node, key, w, &v));
      (std::string(key) == "flicker" ? f.flicker : f.shadow_strength) = v;
    }
  }
  const YAML::Node outages = node["outages"];
  if (outages.IsDefined() && !outages.IsNull()) {
    if (!outages.IsSequence()) return InvalidArgumentError(w + ".outages: expected a list, got " + Repr(outages));
    for (size_t i = 0; i < outages.size(); ++i) {
      const std::string wi = w + ".outages[" + std::to_string(i) + "]";
      const YAML::Node o = outages[i];
      if (!o.IsMap()) return InvalidArgumentError(wi + ": expected a map, got " + Repr(o));
      HC_RETURN_IF_ERROR(CheckKnownKeys(o, {"camera", "at_s", "duration_s", "mode"}, wi));
      OutageFault out;
      HC_RETURN_IF_ERROR(Read(o, "camera", wi, &out.camera));
      HC_RETURN_IF_ERROR(Read(o, "at_s", wi, &out.at_s));
      HC_RETURN_IF_ERROR(Read(o, "duration_s", wi, &out.duration_s));
      std::string mode = OutageModeName(out.mode);
      HC_RETURN_IF_ERROR(Read(o, "mode", wi, &mode));
      auto m = ParseOutageMode(mode);
      if (!m.ok()) return m.status().WithContext(wi + ".mode");
      out.mode = *m;
      f.outages.push_back(out);
    }
  }
  std::stable_sort(f.outages.begin(), f.outages.end(),
                   [](const OutageFault& a, const OutageFault& b) { return a.at_s < b.at_s; });
  Status s = f.Validate();
  if (!s.ok()) return s.WithContext(where);
  return f;
}

void ApplyRendererFaults(const FaultOptions& faults, SimOptions* options) {
  if (faults.flicker) options->flicker = *faults.flicker;
  if (faults.shadow_strength) options->shadow_strength = *faults.shadow_strength;
}

double FaultPlan::Uniform(uint64_t stream, int camera, int64_t trigger_index) const {
  uint64_t h = Mix(options_.seed ^ Mix(stream));
  h = Mix(h ^ static_cast<uint64_t>(camera));
  h = Mix(h ^ static_cast<uint64_t>(trigger_index));
  return static_cast<double>(h >> 11) * 0x1.0p-53;  // [0, 1)
}

bool FaultPlan::DropsFrame(int camera, int64_t trigger_index) const {
  if (options_.drop_rate <= 0.0) return false;
  return Uniform(1, camera, trigger_index) < options_.drop_rate;
}

int64_t FaultPlan::TimestampJitterNs(int camera, int64_t trigger_index) const {
  if (options_.timestamp_jitter_us <= 0.0) return 0;
  // Box–Muller from two independent uniforms; 1 - u keeps the log finite.
  const double u1 = 1.0 - Uniform(2, camera, trigger_index);
  const double u2 = Uniform(3, camera, trigger_index);
  double z = std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
  z = std::clamp(z, -4.0, 4.0);
  return static_cast<int64_t>(std::llround(z * options_.timestamp_jitter_us * 1000.0));
}

std::vector<OutageFault> FaultPlan::OutagesOf(int camera) const {
  std::vector<OutageFault> out;
  for (const auto& o : options_.outages) {
    if (o.camera == camera) out.push_back(o);
  }
  return out;
}

}  // namespace hullcast::sim
