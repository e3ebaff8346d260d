// Faults of the simulated studio (issue 3): cameras that stop answering and come
// back, frames lost whole, timestamp jitter, and the renderer's lighting faults
// (flicker, shadow strength), all from the studio config's `sim.faults` section:
//
//   sim:
//     faults:
//       seed: 7                  # every random decision below derives from it
//       drop_rate: 0.05          # fraction of frames lost whole (per camera and trigger)
//       timestamp_jitter_us: 200 # std. dev. of Gaussian noise on the GVSP timestamps
//       outages:                 # a camera stops answering for duration_s, then returns
//         - {camera: 3, at_s: 2.0, duration_s: 1.5, mode: link}
//       flicker: 0.1             # passed to the renderer (SimOptions::flicker)
//       shadow_strength: 0.8     # passed to the renderer (SimOptions::shadow_strength)
//
// Decisions are pure functions of (seed, camera, trigger index), not of timing or
// thread order, so a run with the same triggers loses the same frames: tests and the
// capture daemon's tests can predict them (FaultPlan) and check them against the
// trigger record.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "core/status.h"

namespace hullcast::sim {

struct SimOptions;

// How a camera goes away. kLink: the network link drops (cable pulled) — the
// device keeps its registers, so a controller whose heartbeat outlives the gap
// (Aravis retries for a few seconds) resumes with the same session. kPowerCycle:
// the device reboots — registers back to power-on defaults (acquisition stopped,
// no controller, default pixel format and size), the controller must reopen and
// configure it again, exactly as after a real camera's power loss.
enum class OutageMode { kLink, kPowerCycle };

struct OutageFault {
  int camera = 0;           // camera index (0 = cam00)
  double at_s = 1.0;        // seconds after serving starts
  double duration_s = 2.0;  // seconds without any answer (GVCP or GVSP)
  OutageMode mode = OutageMode::kLink;
};

struct FaultOptions {
  uint64_t seed = 1;
  double drop_rate = 0.0;            // [0, 1]; 0 = no frame is lost
  double timestamp_jitter_us = 0.0;  // >= 0; 0 = timestamps exactly when the frame was filled
  std::vector<OutageFault> outages;  // sorted by at_s after parsing
  // Renderer faults, applied to SimOptions by ApplyRendererFaults (unset = the sim
  // section's own value).
  std::optional<double> flicker;
  std::optional<double> shadow_strength;

  bool any() const {
    return drop_rate > 0 || timestamp_jitter_us > 0 || !outages.empty() || flicker || shadow_strength;
  }
  // `num_cameras` < 0 skips the camera-index range check.
  Status Validate(int num_cameras = -1) const;
  // Reads `sim_section["faults"]` (absent = no faults); errors name `where` and the key.
  static Result<FaultOptions> FromYaml(const YAML::Node& sim_section, const std::string& where);
};

const char* OutageModeName(OutageMode mode);
Result<OutageMode> ParseOutageMode(const std::string& name);

// Copies the renderer's fault options into the studio's options.
void ApplyRendererFaults(const FaultOptions& faults, SimOptions* options);

// The deterministic decisions of a FaultOptions.
class FaultPlan {
 public:
  explicit FaultPlan(FaultOptions options = {}) : options_(std::move(options)) {}

  const FaultOptions& options() const { return options_; }
  // True when the frame of `camera` for `trigger_index` is lost in transmission.
  bool DropsFrame(int camera, int64_t trigger_index) const;
  // Signed offset added to that frame's GVSP timestamp, nanoseconds (Gaussian,
  // std. dev. timestamp_jitter_us, clamped to ±4 sigma).
  int64_t TimestampJitterNs(int camera, int64_t trigger_index) const;
  // Outages of one camera, sorted by start.
  std::vector<OutageFault> OutagesOf(int camera) const;

 private:
  double Uniform(uint64_t stream, int camera, int64_t trigger_index) const;
  FaultOptions options_;
};

}  // namespace hullcast::sim
