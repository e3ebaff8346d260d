// EPVH hulls of simulator frames with transferred part labels, shared by the
// EPVH segmentation test and the segmentation benchmark: the studio renders
// each camera's mask, recon extracts contours and computes the exact polyhedral
// hull, and each hull vertex takes the `part` of the nearest truth vertex
// (issue 7's evaluation rule). Header-only: both targets already link the
// simulator and recon libraries.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "core/mesh.h"
#include "core/status.h"
#include "recon/contours.h"
#include "recon/epvh.h"
#include "simulator/studio.h"
#include "tracking/segmentation_metrics.h"

namespace hullcast::tracking::testing {

struct HullFrame {
  TriangleMesh hull;
  std::vector<int32_t> truth;  // transferred part labels, one per hull vertex
};

inline Result<HullFrame> MakeEpvhHull(const sim::Studio& studio, int64_t index) {
  HullFrame out;
  std::vector<recon::EpvhView> views;
  for (int c = 0; c < studio.num_cameras(); ++c) {
    cv::Mat mask;
    HC_RETURN_IF_ERROR(studio.RenderMask(index, c, &mask));
    HC_ASSIGN_OR_RETURN(recon::Contours contours, recon::ExtractContours(mask));
    views.push_back({studio.cameras()[c], contours.silhouette});
  }
  HC_ASSIGN_OR_RETURN(recon::EpvhResult epvh, recon::ComputeEpvh(views));
  out.hull = std::move(epvh.mesh);
  HC_ASSIGN_OR_RETURN(sim::SimFrame frame, studio.Render(index, /*images=*/false, /*truth=*/true));
  out.truth = TransferLabels(frame.truth.positions, frame.truth.int_attributes.at("part"), out.hull.positions);
  return out;
}

}  // namespace hullcast::tracking::testing
