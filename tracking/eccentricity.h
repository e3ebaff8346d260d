// Geodesic eccentricity (§2.5.2, §4.4.1; Hilaga et al. 2001): the mean geodesic
// distance from a vertex to the rest of its surface. Its maxima are the
// protrusions (hands, feet, head), where the segmentation starts.
#pragma once

#include <vector>

#include "tracking/mesh_graph.h"

namespace hullcast::tracking {

// Approximates the mean geodesic distance with `samples` patch centres spread
// by farthest-point sampling (one Dijkstra each on the edge graph of a coarse
// mesh, as the thesis does after simplification), then normalises it per
// connected component to [0, 1] (0 = most central, 1 = most protruding).
std::vector<double> GeodesicEccentricity(const VertexGraph& graph, int samples);

}  // namespace hullcast::tracking
