// Closed surface meshes for the simulator's actors and props.
#pragma once

#include <functional>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "core/mesh.h"

namespace hullcast::sim {

// Zero level set of `field` (negative inside) on a regular grid over [lo, hi]
// (padded by two cells) by marching tetrahedra: each cube is split into the six
// Kuhn tetrahedra, which tile space consistently, so the piecewise-linear level
// set is a closed, oriented 2-manifold whatever the field (Doi & Koide 1991;
// orientation is decided combinatorially, never from a sliver's normal). Then
// `smoothing_iterations` rounds of Laplacian smoothing, each followed by a Newton
// projection back onto the level set, even out the marching-tetrahedra slivers
// without changing connectivity. Faces are counter-clockwise seen from outside.
TriangleMesh ExtractIsosurface(const std::function<double(const Eigen::Vector3d&)>& field,
                               const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, double step,
                               int smoothing_iterations);

// Closed surface of revolution about z: profile = (z, radius) samples from the
// bottom pole to the top pole (radii of the first and last entries are ignored:
// the poles are single vertices), `segments` vertices around.
TriangleMesh LatheMesh(const std::vector<std::pair<double, double>>& profile, int segments);

}  // namespace hullcast::sim
