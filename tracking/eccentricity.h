// Geodesic eccentricity (§2.5.2, §4.4.1; Hilaga et al. 2001): the mean geodesic
// distance from a point to the rest of its shape. Its maxima are the
// protrusions (hands, feet, head), where the segmentation starts.
#pragma once

#include <vector>

#include "tracking/mesh_graph.h"

namespace hullcast::tracking {

// Approximates the mean graph distance with `samples` patch centres spread by
// farthest-point sampling (one Dijkstra each: the thesis' coarse patch graph),
// each centre weighted by the total `weights` of the nodes nearest to it
// (uniform when `weights` is null), then normalises it per connected
// component to [0, 1] (0 = most central, 1 = most protruding).
std::vector<double> GeodesicEccentricity(const VertexGraph& graph, int samples,
                                         const std::vector<double>* weights = nullptr);

}  // namespace hullcast::tracking
