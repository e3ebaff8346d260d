#include <algorithm>
#include <sstream>

#include "core/config.h"
#include "simulator/studio.h"

namespace hullcast::sim {

const std::vector<std::string>& MotionNames() {
  static const std::vector<std::string> kNames = {"walk", "dance", "handshake", "enter_exit", "juggle", "spin"};
  return kNames;
}

Status SimOptions::Validate() const {
  const auto& names = MotionNames();
  if (std::find(names.begin(), names.end(), motion) == names.end()) {
    return InvalidArgumentError("sim.motion: '" + motion + "' is not one of walk, dance, handshake, enter_exit, juggle, spin");
  }
  if (num_cameras < 1 || num_cameras > 64)
    return InvalidArgumentError("sim.num_cameras: " + std::to_string(num_cameras) + " is not in 1..64");
  if (layout != "ring" && layout != "dome")
    return InvalidArgumentError("sim.layout: '" + layout + "' is not one of ring, dome");
  for (double h : ring_heights)
    if (!(h > 0.1 && h < 3.9)) return InvalidArgumentError("sim.ring_heights: " + std::to_string(h) + " is not in (0.1, 3.9) m");
  if (!(ring_radius >= 2.0 && ring_radius <= 5.5))
    return InvalidArgumentError("sim.ring_radius: " + std::to_string(ring_radius) + " is not in [2, 5.5] m");
  if (width < 16 || width > 1920 || height < 16 || height > 1080)
    return InvalidArgumentError("sim.width/height: " + std::to_string(width) + "x" + std::to_string(height) +
                                " is not within 16x16..1920x1080");
  if (!(frame_rate > 0 && frame_rate <= 1000))
    return InvalidArgumentError("sim.frame_rate: " + std::to_string(frame_rate) + " is not in (0, 1000] Hz");
  if (!(focal_px >= 0 && focal_px < 1e5)) return InvalidArgumentError("sim.focal_px: must be >= 0 (0 = automatic)");
  if (!(noise_sigma >= 0 && noise_sigma <= 64)) return InvalidArgumentError("sim.noise_sigma: must be in [0, 64]");
  if (!(shadow_strength >= 0 && shadow_strength <= 1)) return InvalidArgumentError("sim.shadow_strength: must be in [0, 1]");
  if (!(flicker >= 0 && flicker <= 1)) return InvalidArgumentError("sim.flicker: must be in [0, 1]");
  if (!(exposure_us > 0 && exposure_us <= 1e6)) return InvalidArgumentError("sim.exposure_us: must be in (0, 1e6]");
  if (!(gain_db >= -20 && gain_db <= 40)) return InvalidArgumentError("sim.gain_db: must be in [-20, 40]");
  if (!(actor_height >= 0.8 && actor_height <= 2.2))
    return InvalidArgumentError("sim.actor_height: " + std::to_string(actor_height) + " is not in [0.8, 2.2] m");
  if (empty_frames < 0)
    return InvalidArgumentError("sim.empty_frames: " + std::to_string(empty_frames) + " is negative");
  if (!(mesh_step >= 0.015 && mesh_step <= 0.08))
    return InvalidArgumentError("sim.mesh_step: " + std::to_string(mesh_step) + " is not in [0.015, 0.08] m");
  return Status::Ok();
}

Result<SimOptions> SimOptions::FromYaml(const YAML::Node& node, const std::string& where) {
  SimOptions o;
  if (!node.IsDefined() || node.IsNull()) return o;
  if (!node.IsMap()) return InvalidArgumentError(where + ": expected a map");
  HC_RETURN_IF_ERROR(ReadOptional(node, "motion", where, &o.motion));
  HC_RETURN_IF_ERROR(ReadOptional(node, "seed", where, &o.seed));
  HC_RETURN_IF_ERROR(ReadOptional(node, "num_cameras", where, &o.num_cameras));
  HC_RETURN_IF_ERROR(ReadOptional(node, "layout", where, &o.layout));
  HC_RETURN_IF_ERROR(ReadOptional(node, "ring_radius", where, &o.ring_radius));
  HC_RETURN_IF_ERROR(ReadOptional(node, "width", where, &o.width));
  HC_RETURN_IF_ERROR(ReadOptional(node, "height", where, &o.height));
  HC_RETURN_IF_ERROR(ReadOptional(node, "frame_rate", where, &o.frame_rate));
  HC_RETURN_IF_ERROR(ReadOptional(node, "focal_px", where, &o.focal_px));
  HC_RETURN_IF_ERROR(ReadOptional(node, "distortion", where, &o.distortion));
  HC_RETURN_IF_ERROR(ReadOptional(node, "noise_sigma", where, &o.noise_sigma));
  HC_RETURN_IF_ERROR(ReadOptional(node, "shadow_strength", where, &o.shadow_strength));
  HC_RETURN_IF_ERROR(ReadOptional(node, "flicker", where, &o.flicker));
  HC_RETURN_IF_ERROR(ReadOptional(node, "exposure_us", where, &o.exposure_us));
  HC_RETURN_IF_ERROR(ReadOptional(node, "gain_db", where, &o.gain_db));
  HC_RETURN_IF_ERROR(ReadOptional(node, "actor_height", where, &o.actor_height));
  HC_RETURN_IF_ERROR(ReadOptional(node, "mesh_step", where, &o.mesh_step));
  HC_RETURN_IF_ERROR(ReadOptional(node, "empty_frames", where, &o.empty_frames));
  const YAML::Node heights = node["ring_heights"];
  if (heights.IsDefined() && !heights.IsNull()) {
    if (!heights.IsSequence()) return InvalidArgumentError(where + ": ring_heights: expected a list of numbers");
    for (size_t i = 0; i < heights.size(); ++i) {
      try {
        o.ring_heights.push_back(heights[i].as<double>());
      } catch (const YAML::Exception&) {
        return InvalidArgumentError(where + ": ring_heights[" + std::to_string(i) + "]: not a number");
      }
    }
  }
  Status st = o.Validate();
  if (!st.ok()) return st.WithContext(where);
  return o;
}

}  // namespace hullcast::sim
