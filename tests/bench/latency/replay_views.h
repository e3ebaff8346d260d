// The simulated room's views as the capture daemon would publish them, for the
// benches of the recon + server half (latency_bench --source replay,
// worker_bench): the simulator's RenderView, capture's SilhouetteExtractor on
// the mask and capture's JPEG encoder on the colour image, as
// capture/capture_daemon.cc does. Frame ids and times are left to the caller.
#pragma once

#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "core/calibration_io.h"
#include "core/status.h"
#include "proto/messages.h"

namespace hullcast::bench {

struct ReplayRoom {
  std::vector<CameraCalibration> cameras;            // the simulator's, by camera id
  std::vector<std::vector<v1::SilhouetteFrame>> frames;  // [frame][camera]
};

// `distinct` frames of the performance after the empty stage, from the `sim:`
// section of the studio config at `config`.
Result<ReplayRoom> RenderReplay(const std::string& config, int distinct);
// The same from the `sim:` section itself (`where` names it in errors).
Result<ReplayRoom> RenderReplaySim(const YAML::Node& sim, const std::string& where, int distinct);

}  // namespace hullcast::bench
