#include "capture/silhouette.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "core/clock.h"

namespace hullcast::capture {

Status CleanupOptions::Validate() const {
  if (open_radius < 0 || open_radius > 16) return InvalidArgumentError("cleanup options: open_radius must be in [0, 16]");
  if (close_radius < 0 || close_radius > 16)
    return InvalidArgumentError("cleanup options: close_radius must be in [0, 16]");
  if (min_component_area < 0) return InvalidArgumentError("cleanup options: min_component_area must be >= 0");
  if (max_hole_area < 0) return InvalidArgumentError("cleanup options: max_hole_area must be >= 0");
  return Status::Ok();
}

Status SilhouetteOptions::Validate() const {
  HC_RETURN_IF_ERROR(cleanup.Validate());
  if (!(simplify_tolerance_px >= 0) || !std::isfinite(simplify_tolerance_px))
    return InvalidArgumentError("silhouette options: simplify_tolerance_px must be a finite value >= 0");
  return Status::Ok();
}

SilhouetteExtractor::SilhouetteExtractor(SilhouetteOptions options) : options_(std::move(options)) {}

Status SilhouetteExtractor::SetOptions(const SilhouetteOptions& options) {
  HC_RETURN_IF_ERROR(options.Validate());
  options_ = options;
  return Status::Ok();
}

Status SilhouetteExtractor::Process(const BackgroundModel& model, const ImageView& image, cv::Mat* mask,
                                    SilhouetteResult* out) {
  Stopwatch watch;
  HC_RETURN_IF_ERROR(model.Subtract(image, &bits_));
  const double subtract_ms = watch.ElapsedMs();
  HC_RETURN_IF_ERROR(ProcessBits(&bits_, mask, out));
  out->summary.subtract_ms = subtract_ms;
  out->summary.total_ms = watch.ElapsedMs();
  return Status::Ok();
}

Status SilhouetteExtractor::ProcessMask(const cv::Mat& raw_mask, cv::Mat* mask, SilhouetteResult* out) {
  if (raw_mask.empty()) return InvalidArgumentError("silhouette: empty mask");
  if (raw_mask.type() != CV_8UC1)
    return InvalidArgumentError("silhouette: mask must be CV_8UC1, got type " + std::to_string(raw_mask.type()));
  Stopwatch watch;
  MatToBits(raw_mask, &bits_);
  HC_RETURN_IF_ERROR(ProcessBits(&bits_, mask, out));
  out->summary.total_ms = watch.ElapsedMs();
  return Status::Ok();
}

Status SilhouetteExtractor::ProcessBits(BitMask* bits, cv::Mat* mask, SilhouetteResult* out) {
  HC_RETURN_IF_ERROR(options_.Validate());
  if (bits->width <= 0 || bits->height <= 0) return InvalidArgumentError("silhouette: empty mask");
  out->silhouette.clear();
  out->summary = {};
  Stopwatch watch;
  Cleanup(bits, &out->summary.cleanup);
  cv::Mat* m = mask ? mask : &mask_;
  RunsToMat(final_, m);
  out->summary.cleanup_ms = watch.ElapsedMs();
  watch.Reset();
  Contours(*m, out);
  out->summary.contour_ms = watch.ElapsedMs();
  out->summary.total_ms = out->summary.cleanup_ms + out->summary.contour_ms;
  return Status::Ok();
}

void SilhouetteExtractor::Cleanup(BitMask* bits, CleanupSummary* s) {
  const CleanupOptions& o = options_.cleanup;
  if (o.open_radius > 0) Open(bits, o.open_radius, &scratch_);
  if (o.close_radius > 0) Close(bits, o.close_radius, &scratch_);
  BitsToRuns(*bits, &fg_);
  const RunMask* current = &fg_;
  if (o.min_component_area > 0) {
    LabelRuns(fg_, Connectivity::kEight, &fg_labels_, &parent_);
    kept_.Clear(fg_.width, fg_.height);
    for (int y = 0; y < fg_.height; ++y) {
      for (int32_t i = fg_.RowBegin(y); i < fg_.RowEnd(y); ++i) {
        if (fg_labels_.area[fg_labels_.label[i]] >= o.min_component_area) kept_.runs.push_back(fg_.runs[i]);
      }
      kept_.row_begin[y + 1] = static_cast<int32_t>(kept_.runs.size());
    }
    for (int l = 0; l < fg_labels_.count; ++l) {
      if (fg_labels_.area[l] < o.min_component_area) {
        ++s->components_removed;
        s->pixels_removed += fg_labels_.area[l];
      }
    }
    current = &kept_;
  }
  if (o.max_hole_area > 0) {
    ComplementRuns(*current, &bg_);
    LabelRuns(bg_, Connectivity::kFour, &bg_labels_, &parent_);
    filled_.Clear(bg_.width, bg_.height);
    for (int y = 0; y < bg_.height; ++y) {
      for (int32_t i = bg_.RowBegin(y); i < bg_.RowEnd(y); ++i) {
        const int32_t l = bg_labels_.label[i];
        if (!bg_labels_.touches_border[l] && bg_labels_.area[l] < o.max_hole_area) filled_.runs.push_back(bg_.runs[i]);
      }
      filled_.row_begin[y + 1] = static_cast<int32_t>(filled_.runs.size());
    }
    for (int l = 0; l < bg_labels_.count; ++l) {
      if (!bg_labels_.touches_border[l] && bg_labels_.area[l] < o.max_hole_area) {
        ++s->holes_filled;
        s->pixels_filled += bg_labels_.area[l];
      }
    }
    MergeRuns(*current, filled_, &final_);
  } else {
    final_ = *current;
  }
  s->foreground_pixels = final_.Area();
}

namespace {

constexpr int kDx[4] = {1, 0, -1, 0};  // E, S, W, N (y down: S is +y)
constexpr int kDy[4] = {0, 1, 0, -1};

struct MaskAccess {
  const uint8_t* data;
  size_t stride;
  int w, h;
  bool operator()(int x, int y) const {
    return static_cast<unsigned>(x) < static_cast<unsigned>(w) && static_cast<unsigned>(y) < static_cast<unsigned>(h) &&
           data[static_cast<size_t>(y) * stride + x] != 0;
  }
  // The edge leaving corner (cx, cy) in direction d is a boundary edge with the
  // foreground on its right (screen coordinates, y down).
  bool Edge(int cx, int cy, int d) const {
    switch (d) {
      case 0: return (*this)(cx, cy) && !(*this)(cx, cy - 1);
      case 1: return (*this)(cx - 1, cy) && !(*this)(cx, cy);
      case 2: return (*this)(cx - 1, cy - 1) && !(*this)(cx - 1, cy);
      default: return (*this)(cx, cy - 1) && !(*this)(cx - 1, cy - 1);
    }
  }
};

// Follows the crack boundary from the edge (sx, sy, sd) until it returns to it,
// recording the corners where it turns. Keeping the foreground on the right makes
// outer rings positive and holes negative in the shoelace sense of core/polygon.h.
// At a saddle (two foreground pixels touching at a corner) turning left first joins
// them, which is 8-connectivity of the foreground.
void TraceRing(const MaskAccess& m, int sx, int sy, int sd, std::vector<int32_t>* corners) {
  corners->clear();
  int cx = sx, cy = sy, d = sd;
  const int64_t max_steps = 4 * (static_cast<int64_t>(m.w) + 1) * (m.h + 1);
  for (int64_t step = 0; step < max_steps; ++step) {
    cx += kDx[d];
    cy += kDy[d];
    const int left = (d + 3) & 3, right = (d + 1) & 3;
    int nd;
    if (m.Edge(cx, cy, left)) nd = left;
    else if (m.Edge(cx, cy, d)) nd = d;
    else nd = right;
    if (nd != d) {
      corners->push_back(cx);
      corners->push_back(cy);
    }
    d = nd;
    if (cx == sx && cy == sy && d == sd) return;
  }
}

int RowOfRun(const RunMask& rm, int32_t run) {
  // row_begin is non-decreasing; the row is the last y with row_begin[y] <= run.
  const auto it = std::upper_bound(rm.row_begin.begin(), rm.row_begin.end(), run);
  return static_cast<int>(it - rm.row_begin.begin()) - 1;
}

double SegmentDistance2(double px, double py, double ax, double ay, double bx, double by) {
  const double vx = bx - ax, vy = by - ay;
  const double wx = px - ax, wy = py - ay;
  const double vv = vx * vx + vy * vy;
  double t = vv > 0 ? (wx * vx + wy * vy) / vv : 0;
  t = std::clamp(t, 0.0, 1.0);
  const double dx = wx - t * vx, dy = wy - t * vy;
  return dx * dx + dy * dy;
}

}  // namespace

void SimplifyClosedRing(const std::vector<int32_t>& xy, double tolerance, std::vector<int32_t>* keep) {
  keep->clear();
  const int n = static_cast<int>(xy.size() / 2);
  if (n == 0) return;
  if (tolerance <= 0 || n <= 3) {
    for (int i = 0; i < n; ++i) keep->push_back(i);
    return;
  }
  auto px = [&](int i) { return static_cast<double>(xy[2 * (i % n)]); };
  auto py = [&](int i) { return static_cast<double>(xy[2 * (i % n) + 1]); };
  // Split the ring at vertex 0 and the vertex farthest from it.
  int far = 1;
  double best = -1;
  for (int i = 1; i < n; ++i) {
    const double d = (px(i) - px(0)) * (px(i) - px(0)) + (py(i) - py(0)) * (py(i) - py(0));
    if (d > best) {
      best = d;
      far = i;
    }
  }
  std::vector<uint8_t> flag(n, 0);
  flag[0] = flag[far] = 1;
  const double tol2 = tolerance * tolerance;
  std::vector<std::pair<int, int>> stack = {{0, far}, {far, n}};  // index n is vertex 0 again
  while (!stack.empty()) {
    const auto [a, b] = stack.back();
    stack.pop_back();
    if (b - a < 2) continue;
    int idx = -1;
    double dmax = -1;
    for (int i = a + 1; i < b; ++i) {
      const double d = SegmentDistance2(px(i), py(i), px(a), py(a), px(b), py(b));
      if (d > dmax) {
        dmax = d;
        idx = i;
      }
    }
    if (dmax > tol2) {
      flag[idx] = 1;
      stack.push_back({a, idx});
      stack.push_back({idx, b});
    }
  }
  int kept = 0;
  for (int i = 0; i < n; ++i) kept += flag[i];
  if (kept < 3) {
    // A ring must keep an area: add the vertex farthest from the chord.
    int idx = -1;
    double dmax = -1;
    for (int i = 0; i < n; ++i) {
      if (flag[i]) continue;
      const double d = SegmentDistance2(px(i), py(i), px(0), py(0), px(far), py(far));
      if (d > dmax) {
        dmax = d;
        idx = i;
      }
    }
    if (idx >= 0) flag[idx] = 1;
  }
  for (int i = 0; i < n; ++i) {
    if (flag[i]) keep->push_back(i);
  }
}

void SilhouetteExtractor::Contours(const cv::Mat& mask, SilhouetteResult* out) {
  LabelRuns(final_, Connectivity::kEight, &fg_labels_, &parent_);
  ComplementRuns(final_, &holes_);
  LabelRuns(holes_, Connectivity::kFour, &bg_labels_, &parent_);
  const MaskAccess access{mask.ptr<uint8_t>(0), mask.step[0], mask.cols, mask.rows};
  const double tol = options_.simplify_tolerance_px;
  SilhouetteSummary& s = out->summary;

  auto emit = [&](Ring* ring) {
    const int nc = static_cast<int>(corners_.size() / 2);
    s.boundary_corners += nc;
    ring->clear();
    if (tol <= 0) {
      // Exact crack boundary: corner (cx, cy) of the pixel grid is at (cx − 0.5, cy − 0.5).
      ring->reserve(nc);
      for (int i = 0; i < nc; ++i) ring->emplace_back(corners_[2 * i] - 0.5, corners_[2 * i + 1] - 0.5);
    } else {
      // Simplify the mid-crack polygon (through the midpoints of the unit boundary
      // edges) rather than the staircase corners: it cuts each one-pixel step in
      // half, which is the digitised curve's best estimate, so the simplified ring
      // neither gains nor loses area systematically. On a straight stretch the
      // midpoints are collinear, so only the first and last of each stretch matter.
      // Doubled coordinates keep them integers.
      mid_.clear();
      for (int i = 0; i < nc; ++i) {
        const int j = (i + 1) % nc;
        const int ax = corners_[2 * i], ay = corners_[2 * i + 1];
        const int bx = corners_[2 * j], by = corners_[2 * j + 1];
        const int len = std::abs(bx - ax) + std::abs(by - ay);
        const int dx = (bx > ax) - (bx < ax), dy = (by > ay) - (by < ay);
        mid_.push_back(2 * ax + dx);
        mid_.push_back(2 * ay + dy);
        if (len > 1) {
          mid_.push_back(2 * bx - dx);
          mid_.push_back(2 * by - dy);
        }
      }
      SimplifyClosedRing(mid_, 2 * tol, &keep_);
      ring->reserve(keep_.size());
      for (int32_t i : keep_) ring->emplace_back(0.5 * mid_[2 * i] - 0.5, 0.5 * mid_[2 * i + 1] - 0.5);
    }
    s.vertices += static_cast<int64_t>(ring->size());
  };

  out->silhouette.resize(fg_labels_.count);
  for (int l = 0; l < fg_labels_.count; ++l) {
    const int32_t run = fg_labels_.first_run[l];
    const int y = RowOfRun(final_, run);
    TraceRing(access, final_.runs[run].x0, y, /*E*/ 0, &corners_);
    emit(&out->silhouette[l].outer);
  }
  for (int l = 0; l < bg_labels_.count; ++l) {
    if (bg_labels_.touches_border[l]) continue;
    const int32_t run = bg_labels_.first_run[l];
    const int y = RowOfRun(holes_, run);
    const int x0 = holes_.runs[run].x0;
    // The pixel above a hole's first pixel is foreground of the ring that encloses it.
    const int32_t above = final_.Find(x0, y - 1);
    if (above < 0) continue;  // cannot happen for a 4-connected hole; keep going regardless
    TraceRing(access, x0 + 1, y, /*W*/ 2, &corners_);
    PolygonWithHoles& poly = out->silhouette[fg_labels_.label[above]];
    poly.holes.emplace_back();
    emit(&poly.holes.back());
    ++s.holes;
  }
  s.polygons = fg_labels_.count;
  s.cleanup.components = fg_labels_.count;
  s.cleanup.holes = s.holes;
}

}  // namespace hullcast::capture
