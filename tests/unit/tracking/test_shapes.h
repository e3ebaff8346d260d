// Analytic test shapes for the tracking tests and benchmarks: unions of
// capsules (spheres are capsules of zero length) meshed as one closed
// manifold surface by marching tetrahedra on a signed distance grid. Each
// vertex carries the `part` label of the primitive it lies on, so the shapes
// come with ground truth like the simulator's humanoids.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/mesh.h"

namespace hullcast::tracking::testing {

struct Capsule {
  Eigen::Vector3d a, b;
  double radius;
  int32_t part;
};

// Meshes the union of the capsules with grid cells of size `cell`. The result
// is closed, manifold, outward oriented, with int_attributes["part"].
TriangleMesh MeshCapsuleUnion(const std::vector<Capsule>& parts, double cell);

// A centre ball (part 0) with `arms` capsules (parts 1..arms) spread over a sphere.
std::vector<Capsule> Star(int arms, double arm_length = 0.55, double arm_radius = 0.08, double ball_radius = 0.2);
// Two capsules at a right angle.
std::vector<Capsule> LShape();
// Two balls joined by a thin bar.
std::vector<Capsule> Dumbbell();
// Torso, head, two arms (upper+lower, elbows bent) and two legs: 1.8 m tall.
std::vector<Capsule> StickFigure();

// "load average 1.23 0.98 0.75 (1/5/15 min)": the tracking benchmarks print
// it beside their figures (measured while other work runs, wall time is
// inflated more than CPU time).
std::string LoadAverageText();

}  // namespace hullcast::tracking::testing
