// Camera layouts of the studio: a ring at several heights or a dome, all cameras
// looking at the centre of the capture volume with a focal length that keeps the
// whole volume in view.
#pragma once

#include <vector>

#include "core/camera.h"
#include "simulator/studio.h"

namespace hullcast::sim {

// The stage: a chroma-green cylinder backdrop around a green floor.
inline constexpr double kBackdropRadius = 6.0;  // m
inline constexpr double kBackdropHeight = 5.0;  // m

// capture_radius/height: the cylinder (on the floor, about z) that must be in view.
std::vector<Camera> MakeCameraRig(const SimOptions& options, double capture_radius, double capture_height);

}  // namespace hullcast::sim
