// Silhouettes of one camera frame (thesis §1.2.2–1.2.3, METHODS.md "Background
// subtraction and silhouettes"): the foreground mask is cleaned (morphology, small
// components removed, small holes filled, thresholds in pixels) and its boundary
// traced as polygons with holes on the pixel boundary (crack edges: the vertices
// are pixel corners, at half-integer coordinates in the convention of core/camera.h
// where pixel (0,0)'s centre is (0,0)), then simplified with a tolerance in pixels
// (Douglas–Peucker). The silhouette discretisation drives the size and accuracy of
// the EPVH mesh downstream, so the tolerance is the knob between the two.
//
// Coordinates are distorted image coordinates (recon undistorts). Outer rings have
// positive shoelace area, holes negative (core/polygon.h). Foreground is
// 8-connected and background 4-connected, so every boundary is a simple closed
// curve and a hole belongs to exactly one outer ring. With a tolerance of 0 the rings
// are the exact crack boundary (their area is the pixel count); with a tolerance the
// mid-crack polygon (edge midpoints, one-pixel steps cut in half) is simplified.
//
// Everything works on bit rows and runs (capture/bitmask.h) with buffers that the
// SilhouetteExtractor keeps between frames.
#pragma once

#include <cstdint>

#include <opencv2/core.hpp>

#include "capture/background_model.h"
#include "capture/bitmask.h"
#include "core/image.h"
#include "core/polygon.h"
#include "core/status.h"

namespace hullcast::capture {

struct CleanupOptions {
  int open_radius = 1;             // (2r+1)² square opening: speckle and one-pixel spurs
  // (2r+1)² square closing: bridges one-pixel cracks, but also the narrow gap
  // between legs or an arm and the body (then filled as a "hole"), which grows
  // the visual hull; off by default, for noisy cameras.
  int close_radius = 0;
  int64_t min_component_area = 400;  // foreground components smaller than this (pixels) are dropped
  int64_t max_hole_area = 400;       // holes smaller than this (pixels) are filled
  Status Validate() const;
};

struct CleanupSummary {
  int components = 0;           // after cleanup
  int holes = 0;                // after cleanup
  int components_removed = 0;
  int holes_filled = 0;
  int64_t pixels_removed = 0;   // by the component threshold (not by morphology)
  int64_t pixels_filled = 0;    // by the hole threshold
  int64_t foreground_pixels = 0;
};

struct SilhouetteOptions {
  CleanupOptions cleanup;
  // Douglas–Peucker tolerance in pixels; 0 keeps every corner of the crack boundary.
  // 0.75 keeps IoU with the mask ≥ 0.99 on 640×480 people while cutting the vertex
  // count to about a sixth of the crack corners (tests/unit/capture/silhouette_test.cc).
  double simplify_tolerance_px = 0.75;
  Status Validate() const;
};

struct SilhouetteSummary {
  int polygons = 0;
  int holes = 0;
  int64_t boundary_corners = 0;  // vertices of the crack boundary before simplification
  int64_t vertices = 0;          // after simplification
  CleanupSummary cleanup;
  double subtract_ms = 0;
  double cleanup_ms = 0;
  double contour_ms = 0;
  double total_ms = 0;
};

struct SilhouetteResult {
  Silhouette silhouette;
  SilhouetteSummary summary;
};

// Reusable per-camera state: one extractor per camera thread (not thread-safe).
class SilhouetteExtractor {
 public:
  explicit SilhouetteExtractor(SilhouetteOptions options = {});
  Status SetOptions(const SilhouetteOptions& options);
  const SilhouetteOptions& options() const { return options_; }

  // Background subtraction + cleanup + contours. `mask` (may be null) receives the
  // cleaned mask, CV_8UC1 0/255.
  Status Process(const BackgroundModel& model, const ImageView& image, cv::Mat* mask, SilhouetteResult* out);
  // Cleanup + contours of a ready mask (CV_8UC1, nonzero = foreground).
  Status ProcessMask(const cv::Mat& raw_mask, cv::Mat* mask, SilhouetteResult* out);
  // Cleanup + contours of foreground bits (modified in place by the morphology).
  Status ProcessBits(BitMask* bits, cv::Mat* mask, SilhouetteResult* out);

 private:
  void Cleanup(BitMask* bits, CleanupSummary* summary);
  void Contours(const cv::Mat& mask, SilhouetteResult* out);

  SilhouetteOptions options_;
  BitMask bits_, scratch_;
  RunMask fg_, bg_, kept_, filled_, final_, holes_;
  RunLabels fg_labels_, bg_labels_;
  std::vector<int32_t> parent_;
  cv::Mat mask_;  // used when the caller passes no mask
  std::vector<int32_t> corners_;  // crack corners of one ring (x, y pairs)
  std::vector<int32_t> keep_;
  std::vector<int32_t> mid_;  // mid-crack points of one ring, doubled coordinates
};

// Douglas–Peucker simplification of a closed ring of integer points (x, y pairs),
// appending the kept points' indices to `keep` in order. Keeps at least 3 points
// of a ring that has 3 or more.
void SimplifyClosedRing(const std::vector<int32_t>& xy, double tolerance, std::vector<int32_t>* keep);

}  // namespace hullcast::capture
