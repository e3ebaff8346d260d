// Silhouette contours from binary masks (METHODS.md, "Background subtraction and
// silhouettes"; thesis §1.2.1): boundaries with holes, sub-pixel, simplified
// with a tolerance in pixels, small components and holes removed.
//
// The boundary is traced along pixel cracks (the edges between a foreground and
// a background pixel) and each crack contributes its midpoint, i.e. the 0.5
// iso-line of the mask as marching squares would give it, moved a little
// towards the background pixel (outward_offset_px): the true outline of a
// pixel-centre-sampled mask lies anywhere between the foreground and the
// background centres, and a contour inside it cuts the truth out of the hull.
// The polygon still separates inside from outside pixel centres, so a hull that
// reprojects onto it rasterises back to the mask. Simplification is
// Douglas–Peucker (optionally one-sided: contain_traced), with separate
// tolerances outwards and inwards, optionally never covering a background
// pixel centre (keep_background_outside: the simplified polygon still
// rasterises to the mask) and seeing the convex pixel corners (corner points:
// a true corner may protrude there). ContourOptions::OutlineBound() combines
// them to hold a true outline within 0.5 px. Foreground is 8-connected
// (diagonal pixels belong to one object), background 4-connected.
#pragma once

#include <vector>

#include <opencv2/core.hpp>

#include "core/image.h"
#include "core/polygon.h"
#include "core/status.h"

namespace hullcast::recon {

struct ContourOptions {
  // Douglas–Peucker tolerance in pixels (METHODS.md default 0.5 px): the
  // silhouette discretisation that drives mesh size and accuracy. 0 keeps every
  // crack midpoint (collinear points are still merged).
  double simplify_tolerance_px = 0.5;
  // How far (pixels) a simplified edge may cut inside the traced points; the
  // tolerance outwards is simplify_tolerance_px. Refined rings scale both.
  double simplify_inward_px = 0.5;
  // Simplified edges leave the centre of every background pixel along the
  // boundary at least background_margin_px outside, so the contour rasterises
  // back to the mask at pixel centres however far outwards it may reach.
  bool keep_background_outside = false;
  // Convex corners of the pixel boundary: a true outline can protrude past
  // the corner of a foreground pixel towards the diagonal background centre,
  // which the midpoint polygon cuts off. With corner_offset_px > 0 the
  // simplification also sees a point at each convex corner (the square corner
  // moved this far along both crack normals) and may cut at most
  // corner_inward_px inside it: a simplified edge then keeps such a corner
  // unless it passes close by it. 0 disables the corner points.
  double corner_offset_px = 0.0;
  double corner_inward_px = 0.35;
  double background_margin_px = 0.05;
  // One-sided simplification: after Douglas–Peucker each simplified edge is
  // moved outwards until it holds every traced point between its ends, so the
  // contour never cuts into the traced outline (it may lie up to the tolerance
  // outside it). Off by default: measured on the truth scenes (issue 4) it
  // costs more than it gives: +26..48 % contour vertices (dino 5,682 → 6,671),
  // hull IoU against the true masks down to 0.986 on juggle (bulges over
  // background pixel centres in concave bends), truth error 0.879 → 0.854 px.
  bool contain_traced = false;
  // Each crack midpoint is moved this far towards the background pixel across
  // the crack. The true outline of a pixel-centre-sampled mask runs anywhere
  // between the foreground and the background centres, i.e. up to 0.5 px
  // outside the midpoints; a contour inside the truth shrinks every cone and
  // the hull misses truth (issue 4: every true vertex within 0.5 px). Below
  // 0.5 the background centres stay outside (on a 45° staircase they are
  // 0.354 px beyond the midpoints), so the contour still rasterises to the mask.
  double outward_offset_px = 0.3;
  // Connected foreground components with fewer pixels are dropped (noise).
  double min_component_area_px = 0.0;
  // Holes with fewer pixels are filled.
  double min_hole_area_px = 0.0;
  // Mask values strictly above this are foreground (DESIGN.md §5: > 127).
  int threshold = 127;

  Status Validate() const;

  // Contours that keep the true outline of a pixel-centre-sampled mask within
  // 0.5 px in the ground-truth test (issue 4, acceptance 2: worst 0.24 / 0.49
  // / 0.48 px on handshake / juggle / enter_exit, hull IoU against the true
  // masks 0.99999+), at about 4× the contour vertices of the defaults: offset
  // 0.4, inward tolerance 0.15, background centres kept outside, a point at
  // every convex corner (0.18 out, cut at most 0.1). Why it costs vertices: a
  // true corner reaching into the diagonal background pixel gives the same
  // mask as a straight 45° edge, so every convex staircase corner is kept.
  static ContourOptions OutlineBound();
};

struct ContourSummary {
  size_t components = 0;          // kept foreground components
  size_t holes = 0;               // kept holes
  size_t dropped_components = 0;  // below min_component_area_px
  size_t dropped_holes = 0;       // below min_hole_area_px
  size_t raw_vertices = 0;        // crack midpoints before simplification
  size_t vertices = 0;            // after simplification
  size_t border_edges = 0;        // edges lying on the image border (objects cut by it)
  size_t refined_rings = 0;       // rings re-simplified with a finer tolerance to stay simple
  double ms = 0.0;
};

struct Contours {
  Silhouette silhouette;  // outer rings positive area, holes negative (core/polygon.h)
  ContourSummary summary;
};

// Mono8 mask, foreground > options.threshold. Pixel coordinates as in
// core/camera.h (pixel (0,0) centre at (0,0)); the image border is the line
// x = -0.5, x = width - 0.5, y = -0.5, y = height - 0.5.
Result<Contours> ExtractContours(const ImageView& mask, const ContourOptions& options = {});
Result<Contours> ExtractContours(const cv::Mat& mask, const ContourOptions& options = {});

// Per vertex k of `ring`: true when the edge k → k+1 runs along the image border
// (both ends within `tolerance_px` of the same or of adjacent border lines). The
// border is not part of the object's outline: EPVH creates no hull faces there
// (METHODS.md: objects cut by an image border must not create border faces).
std::vector<bool> BorderEdges(const Ring& ring, int width, int height, double tolerance_px = 1e-3);

}  // namespace hullcast::recon
