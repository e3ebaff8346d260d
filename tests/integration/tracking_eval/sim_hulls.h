// Simulator frames through the reconstruction, for the tracking evaluation
// and the online benchmark (issue 7: "through EPVH hulls"): the studio renders
// every camera's mask, recon extracts the contours and computes the exact
// polyhedral hull, and each hull vertex takes the `part` of the nearest
// vertex of the true mesh (issue 7's evaluation rule). Header-only: its users
// link the simulator and recon libraries.
#pragma once

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "core/clock.h"
#include "core/mesh.h"
#include "core/status.h"
#include "recon/contours.h"
#include "recon/epvh.h"
#include "simulator/studio.h"
#include "tracking/segmentation_metrics.h"

namespace hullcast::tracking::eval {

struct SimHull {
  int64_t index = 0;
  TriangleMesh hull;            // EPVH output
  std::vector<int32_t> labels;  // per hull vertex: part of the nearest true vertex (-1 for an empty truth)
  TriangleMesh truth;           // the simulator's mesh with its "part" attribute
  double ms_epvh = 0.0;
};

inline Result<SimHull> MakeSimHull(const sim::Studio& studio, int64_t index) {
  SimHull out;
  out.index = index;
  std::vector<recon::EpvhView> views;
  for (int c = 0; c < studio.num_cameras(); ++c) {
    cv::Mat mask;
    HC_RETURN_IF_ERROR(studio.RenderMask(index, c, &mask));
    HC_ASSIGN_OR_RETURN(recon::Contours contours, recon::ExtractContours(mask));
    views.push_back({studio.cameras()[c], contours.silhouette});
  }
  Stopwatch watch;
  HC_ASSIGN_OR_RETURN(recon::EpvhResult epvh, recon::ComputeEpvh(views));
  out.ms_epvh = watch.ElapsedMs();
  out.hull = std::move(epvh.mesh);
  HC_ASSIGN_OR_RETURN(sim::SimFrame frame, studio.Render(index, /*images=*/false, /*truth=*/true));
  out.truth = std::move(frame.truth);
  out.labels = TransferLabels(out.truth.positions, out.truth.int_attributes.at("part"), out.hull.positions);
  return out;
}

}  // namespace hullcast::tracking::eval
