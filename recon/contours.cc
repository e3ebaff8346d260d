#include "recon/contours.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <unordered_map>

#include <opencv2/imgproc.hpp>

#include "core/clock.h"
#include "recon/predicates.h"

namespace hullcast::recon {

Status ContourOptions::Validate() const {
  if (!(simplify_tolerance_px >= 0.0) || !std::isfinite(simplify_tolerance_px)) {
    return InvalidArgumentError("simplify_tolerance_px must be finite and >= 0");
  }
  if (!(min_component_area_px >= 0.0)) return InvalidArgumentError("min_component_area_px must be >= 0");
  if (!(min_hole_area_px >= 0.0)) return InvalidArgumentError("min_hole_area_px must be >= 0");
  if (threshold < 0 || threshold > 254) return InvalidArgumentError("threshold must be in [0, 254]");
  if (!(outward_offset_px >= 0.0 && outward_offset_px < 0.5))
    return InvalidArgumentError("outward_offset_px must be in [0, 0.5)");
  if (!(simplify_inward_px >= 0.0) || !std::isfinite(simplify_inward_px))
    return InvalidArgumentError("simplify_inward_px must be finite and >= 0");
  if (!(background_margin_px >= 0.0 && background_margin_px < 0.5))
    return InvalidArgumentError("background_margin_px must be in [0, 0.5)");
  if (!(corner_offset_px >= 0.0 && corner_offset_px < 0.5))
    return InvalidArgumentError("corner_offset_px must be in [0, 0.5)");
  if (!(corner_inward_px >= 0.0) || !std::isfinite(corner_inward_px))
    return InvalidArgumentError("corner_inward_px must be finite and >= 0");
  return Status::Ok();
}

ContourOptions ContourOptions::OutlineBound() {
  ContourOptions o;
  o.outward_offset_px = 0.4;
  o.simplify_tolerance_px = 0.5;
  o.simplify_inward_px = 0.15;
  o.keep_background_outside = true;
  o.background_margin_px = 0.05;
  o.corner_offset_px = 0.18;
  o.corner_inward_px = 0.1;
  return o;
}

namespace {

// Directions of crack traversal: 0 = +x, 1 = +y, 2 = -x, 3 = -y.
constexpr int kDx[4] = {1, 0, -1, 0};
constexpr int kDy[4] = {0, 1, 0, -1};

constexpr size_t kBgPerPoint = 3;

struct RawLoop {
  std::vector<Eigen::Vector2d> points;  // crack midpoints, original pixel coordinates
  // Per point, kBgPerPoint centres of background pixels next to it (NaN where
  // none; pixels outside the image are none): the one across the crack
  // (midpoints), or those around the corner (mitred corners).
  std::vector<Eigen::Vector2d> background;
  std::vector<uint8_t> corner;  // per point: a convex corner point (else a crack midpoint)
  double crack_area = 0.0;              // signed area of the crack polygon (pixels)
  int left_pixel = 0;                   // padded index of a foreground pixel on its left
};

// Binary padded image: one pixel of background around the mask, so objects that
// touch the border get a closed boundary along x = -0.5 etc.
class Padded {
 public:
  Padded(const ImageView& mask, int threshold) : w_(mask.width + 2), h_(mask.height + 2), fg_(size_t(w_) * h_, 0) {
    for (int y = 0; y < mask.height; ++y) {
      const uint8_t* row = mask.row(y);
      uint8_t* out = &fg_[size_t(y + 1) * w_ + 1];
      for (int x = 0; x < mask.width; ++x) out[x] = row[x * mask.channels] > threshold ? 1 : 0;
    }
  }
  int w() const { return w_; }
  int h() const { return h_; }
  bool fg(int x, int y) const { return x >= 0 && y >= 0 && x < w_ && y < h_ && fg_[size_t(y) * w_ + x]; }
  uint8_t* data() { return fg_.data(); }

 private:
  int w_, h_;
  std::vector<uint8_t> fg_;
};

// Left/right pixel of the crack leaving corner (cx, cy) in direction d. Corner
// (cx, cy) is the top-left corner of padded pixel (cx, cy).
inline void LeftPixel(int cx, int cy, int d, int& px, int& py) {
  switch (d) {
    case 0: px = cx; py = cy; break;
    case 1: px = cx - 1; py = cy; break;
    case 2: px = cx - 1; py = cy - 1; break;
    default: px = cx; py = cy - 1; break;
  }
}
inline void RightPixel(int cx, int cy, int d, int& px, int& py) {
  switch (d) {
    case 0: px = cx; py = cy - 1; break;
    case 1: px = cx; py = cy; break;
    case 2: px = cx - 1; py = cy; break;
    default: px = cx - 1; py = cy - 1; break;
  }
}
// Start corner of side d (the crack traversed in direction d) of pixel (px, py).
inline void StartCorner(int px, int py, int d, int& cx, int& cy) {
  switch (d) {
    case 0: cx = px; cy = py; break;
    case 1: cx = px + 1; cy = py; break;
    case 2: cx = px + 1; cy = py + 1; break;
    default: cx = px; cy = py + 1; break;
  }
}

// One point per crack, its midpoint moved `offset` towards the background
// pixel across it; with corner_offset > 0, also one point at every convex
// corner of the crack path (the foreground pixel's square corner, moved
// corner_offset along both cracks' outward normals): a true outline may
// protrude there towards the diagonal background centre, which midpoints cut
// off by up to 0.35 px more (ContourOptions::corner_offset_px).
std::vector<RawLoop> TraceCracks(const Padded& img, double offset, double corner_offset) {
  const int w = img.w(), h = img.h();
  std::vector<uint8_t> visited(size_t(w) * h, 0);  // bit d: crack on side d traced
  std::vector<RawLoop> loops;
  for (int py = 1; py < h - 1; ++py) {
    for (int px = 1; px < w - 1; ++px) {
      if (!img.fg(px, py)) continue;
      for (int d0 = 0; d0 < 4; ++d0) {
        // The crack on side d0 exists when the neighbour across it is background.
        int rx, ry, cx, cy;
        StartCorner(px, py, d0, cx, cy);
        RightPixel(cx, cy, d0, rx, ry);
        if (img.fg(rx, ry) || (visited[size_t(py) * w + px] >> d0 & 1)) continue;
        RawLoop loop;
        loop.left_pixel = py * w + px;
        int d = d0, lx = px, ly = py;
        do {
          visited[size_t(ly) * w + lx] |= uint8_t(1 << d);
          const int ex = cx + kDx[d], ey = cy + kDy[d];
          // Crack midpoint, moved `offset` towards the background pixel across
          // it (outward normal (dy, -dx): the background lies on the right).
          // Cracks on the image border stay on it (EPVH recognises them there).
          int bx, by;
          RightPixel(cx, cy, d, bx, by);
          const bool on_border = bx == 0 || by == 0 || bx == w - 1 || by == h - 1;
          const double o = on_border ? 0.0 : offset;
          loop.points.emplace_back(cx + 0.5 * kDx[d] - 1.5 + o * kDy[d], cy + 0.5 * kDy[d] - 1.5 - o * kDx[d]);
          loop.corner.push_back(0);
          loop.background.push_back(on_border ? Eigen::Vector2d(NAN, NAN) : Eigen::Vector2d(bx - 1.0, by - 1.0));
          for (size_t k = 1; k < kBgPerPoint; ++k) loop.background.emplace_back(NAN, NAN);
          const int d_in = d, bx_in = bx, by_in = by;
          loop.crack_area += 0.5 * (double(cx) * ey - double(ex) * cy);
          // 8-connected foreground: turn right into a diagonal foreground pixel,
          // else go straight, else turn left.
          int alx, aly, arx, ary;
          LeftPixel(ex, ey, d, alx, aly);
          RightPixel(ex, ey, d, arx, ary);
          if (img.fg(arx, ary)) {
            d = (d + 3) & 3;
          } else if (!img.fg(alx, aly)) {
            d = (d + 1) & 3;
            // A convex corner of the foreground at (ex, ey): the background
            // pixels across both cracks and the diagonal one (arx, ary).
            int bx2, by2;
            RightPixel(ex, ey, d, bx2, by2);
            auto inside = [&](int x, int y) { return x >= 1 && y >= 1 && x < w - 1 && y < h - 1; };
            if (corner_offset > 0 && !on_border && inside(bx2, by2) && inside(arx, ary)) {
              loop.points.emplace_back(ex - 1.5 + corner_offset * (kDy[d_in] + kDy[d]),
                                       ey - 1.5 - corner_offset * (kDx[d_in] + kDx[d]));
              loop.corner.push_back(1);
              loop.background.emplace_back(bx_in - 1.0, by_in - 1.0);
              loop.background.emplace_back(bx2 - 1.0, by2 - 1.0);
              loop.background.emplace_back(arx - 1.0, ary - 1.0);
            }
          }
          cx = ex;
          cy = ey;
          LeftPixel(cx, cy, d, lx, ly);
        } while (!(lx == px && ly == py && d == d0));
        loops.push_back(std::move(loop));
      }
    }
  }
  return loops;
}

double PointSegmentDistance2(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  double t = len2 > 0 ? (p - a).dot(ab) / len2 : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  return (a + t * ab - p).squaredNorm();
}

// Douglas–Peucker on the open chain pts[first..last] (indices modulo n), keeps[]
// marks retained points. One-sided tolerances: the foreground lies on the left
// of the chain (core/polygon.h), and a chord may pass at most `tol_in` inside a
// point of the chain (the point on its right: the polygon loses area there)
// and at most `tol_out` outside one (the point on its left). Iterative to bound
// the stack on long contours.
//
// With `background` (one entry per point, NaN where none), a chord must also
// leave the centre of the background pixel across each crack it replaces at
// least `bg_margin` outside (on its right): so the simplified polygon still
// rasterises to the mask at pixel centres however far out the tolerance lets
// it reach.
void DouglasPeucker(const Ring& pts, size_t first, size_t last, double tol_in, double tol_out,
                    std::vector<uint8_t>& keep, const std::vector<Eigen::Vector2d>* background = nullptr,
                    double bg_margin = 0.0, const std::vector<uint8_t>* corner = nullptr, double tol_corner = 0.0) {
  const size_t n = pts.size();
  std::vector<std::pair<size_t, size_t>> stack{{first, last}};
  while (!stack.empty()) {
    auto [a, b] = stack.back();
    stack.pop_back();
    const size_t span = (b + n - a) % n;
    if (span < 2) continue;
    const Eigen::Vector2d& pa = pts[a];
    const Eigen::Vector2d ab = pts[b] - pa;
    const double len = ab.norm();
    double best = 0.0;
    size_t best_i = a;
    for (size_t k = 1; k < span; ++k) {
      const size_t i = (a + k) % n;
      const Eigen::Vector2d ap = pts[i] - pa;
      // Signed distance, positive on the left; beyond the chord's ends the
      // distance to the nearer end (with the side of the line).
      const double side = ab.x() * ap.y() - ab.y() * ap.x();
      double dist = std::sqrt(PointSegmentDistance2(pts[i], pa, pts[b]));
      if (len > 0 && side < 0) dist = -dist;
      const double t_in = corner && (*corner)[i] ? tol_corner : tol_in;
      double excess = dist >= 0 ? dist - tol_out : -dist - t_in;
      if (background) {
        for (size_t q = 0; q < kBgPerPoint; ++q) {
          const Eigen::Vector2d& g = (*background)[i * kBgPerPoint + q];
          if (std::isnan(g.x())) continue;
          const Eigen::Vector2d ag = g - pa;
          double dg = std::sqrt(PointSegmentDistance2(g, pa, pts[b]));
          if (len > 0 && ab.x() * ag.y() - ab.y() * ag.x() < 0) dg = -dg;
          excess = std::max(excess, dg + bg_margin);  // > 0: the centre is not bg_margin outside
        }
      }
      if (excess > best) {
        best = excess;
        best_i = i;
      }
    }
    if (best > 0) {
      keep[best_i] = 1;
      stack.push_back({a, best_i});
      stack.push_back({best_i, b});
    }
  }
}

// Removes exactly collinear interior points (exact orientation), always.
Ring RemoveCollinear(const Ring& in) {
  Ring out = in;
  bool changed = true;
  while (changed && out.size() > 3) {
    changed = false;
    Ring next;
    next.reserve(out.size());
    const size_t n = out.size();
    for (size_t i = 0; i < n; ++i) {
      const auto& p = out[(i + n - 1) % n];
      const auto& q = out[i];
      const auto& r = out[(i + 1) % n];
      // Drop q when p, q, r are collinear and q lies between p and r.
      if (Orient2dSign(p, q, r) == 0 && (q - p).dot(r - q) >= 0.0 && next.size() + (n - i) > 3) {
        changed = true;
        continue;
      }
      next.push_back(q);
    }
    out.swap(next);
  }
  return out;
}

// Which image border lines (bit mask) a crack midpoint lies on.
int BorderSides(const Eigen::Vector2d& p, int width, int height) {
  int m = 0;
  if (p.x() == -0.5) m |= 1;
  if (p.x() == width - 0.5) m |= 2;
  if (p.y() == -0.5) m |= 4;
  if (p.y() == height - 0.5) m |= 8;
  return m;
}

// Moves every edge of the simplified ring (its kept points, indices into
// `base`) outwards until no point of `base` between its ends lies outside it,
// and joins consecutive moved edges at their lines' intersection (a bevel of
// two points where that would reach far out, at needle-sharp corners). So the
// simplified polygon contains the traced one, locally, with the same number of
// vertices; it lies at most the simplification tolerance outside it.
Ring PushOut(const Ring& base, const std::vector<size_t>& kept) {
  const size_t m = kept.size(), n = base.size();
  std::vector<Eigen::Vector2d> dir(m), nrm(m);
  std::vector<double> shift(m, 0.0);
  for (size_t e = 0; e < m; ++e) {
    const size_t i = kept[e], j = kept[(e + 1) % m];
    const Eigen::Vector2d& a = base[i];
    const Eigen::Vector2d ab = base[j] - a;
    const double len = ab.norm();
    dir[e] = len > 0 ? Eigen::Vector2d(ab / len) : Eigen::Vector2d(1, 0);
    nrm[e] = Eigen::Vector2d(dir[e].y(), -dir[e].x());  // the background side (the right)
    if (!(len > 0)) continue;
    for (size_t k = (i + 1) % n; k != j; k = (k + 1) % n) shift[e] = std::max(shift[e], (base[k] - a).dot(nrm[e]));
  }
  Ring out;
  out.reserve(m + 8);
  for (size_t e = 0; e < m; ++e) {
    const size_t f = (e + m - 1) % m;  // the edge ending at kept[e]
    const Eigen::Vector2d& v = base[kept[e]];
    if (shift[e] == 0 && shift[f] == 0) {
      out.push_back(v);
      continue;
    }
    const Eigen::Vector2d p = v + shift[f] * nrm[f], q = v + shift[e] * nrm[e];
    const double den = dir[f].x() * dir[e].y() - dir[f].y() * dir[e].x();
    bool mitred = false;
    if (std::abs(den) > 1e-6) {
      // p + s dir[f] = q + t dir[e]
      const Eigen::Vector2d pq = q - p;
      const double sf = (pq.x() * dir[e].y() - pq.y() * dir[e].x()) / den;
      const Eigen::Vector2d x = p + sf * dir[f];
      if ((x - v).norm() <= 2.0 * std::max(shift[e], shift[f]) + 1e-9) {
        out.push_back(x);
        mitred = true;
      }
    }
    if (!mitred) {
      out.push_back(p);
      if ((q - p).squaredNorm() > 0) out.push_back(q);
    }
  }
  return out;
}

// `tol` is the tolerance outwards, `tol_in` inwards (scaled with `tol` when
// rings are refined); `background` (aligned with `raw`) enables the
// background-centre constraint of DouglasPeucker.
Ring Simplify(const Ring& raw, double tol, double tol_in, bool contain, int width, int height,
              const std::vector<Eigen::Vector2d>* background = nullptr, double bg_margin = 0.0,
              const std::vector<uint8_t>* corner = nullptr, double tol_corner = 0.0) {
  if (raw.size() <= 3) return raw;
  if (tol <= 0.0) {
    if (!corner) return RemoveCollinear(raw);
    Ring mids;  // corner points only serve the simplification
    for (size_t i = 0; i < raw.size(); ++i) {
      if (!(*corner)[i]) mids.push_back(raw[i]);
    }
    return RemoveCollinear(mids);
  }
  // The background constraint refers to the raw points; exactly collinear
  // points are dropped by the simplification itself.
  Ring base = background || corner ? raw : RemoveCollinear(raw);
  if (base.size() <= 3) return base;
  const size_t n = base.size();
  std::vector<uint8_t> keep(n, 0);
  // Border runs must stay exactly on the border (EPVH recognises and pushes
  // them out): anchor every point where the run starts, ends or turns a corner.
  std::vector<size_t> anchors;
  {
    std::vector<int> side(n);
    for (size_t i = 0; i < n; ++i) side[i] = BorderSides(base[i], width, height);
    for (size_t i = 0; i < n; ++i) {
      if (side[i] && (side[(i + n - 1) % n] != side[i] || side[(i + 1) % n] != side[i])) anchors.push_back(i);
    }
  }
  if (anchors.size() >= 2) {
    for (size_t a : anchors) keep[a] = 1;
    for (size_t k = 0; k < anchors.size(); ++k) {
      DouglasPeucker(base, anchors[k], anchors[(k + 1) % anchors.size()], tol_in, tol, keep, background, bg_margin,
                     corner, tol_corner);
    }
  } else {
    // Anchor the closed ring at point 0 and the point farthest from it.
    size_t far = 0;
    double far_d = -1;
    for (size_t i = 1; i < n; ++i) {
      const double d = (base[i] - base[0]).squaredNorm();
      if (d > far_d) {
        far_d = d;
        far = i;
      }
    }
    keep[0] = keep[far] = 1;
    DouglasPeucker(base, 0, far, tol_in, tol, keep, background, bg_margin, corner, tol_corner);
    DouglasPeucker(base, far, 0, tol_in, tol, keep, background, bg_margin, corner, tol_corner);
  }
  std::vector<size_t> kept;
  for (size_t i = 0; i < n; ++i) {
    if (keep[i]) kept.push_back(i);
  }
  if (kept.size() < 3) return base;
  if (contain) return PushOut(base, kept);
  Ring out;
  for (size_t i : kept) out.push_back(base[i]);
  return out;
}

// Proper or touching intersection of segments ab and cd (exact predicates).
bool SegmentsIntersect(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c,
                       const Eigen::Vector2d& d) {
  const int o1 = Orient2dSign(a, b, c), o2 = Orient2dSign(a, b, d);
  const int o3 = Orient2dSign(c, d, a), o4 = Orient2dSign(c, d, b);
  if (o1 * o2 < 0 && o3 * o4 < 0) return true;
  auto on = [](const Eigen::Vector2d& p, const Eigen::Vector2d& q, const Eigen::Vector2d& r) {
    return std::min(p.x(), q.x()) <= r.x() && r.x() <= std::max(p.x(), q.x()) && std::min(p.y(), q.y()) <= r.y() &&
           r.y() <= std::max(p.y(), q.y());
  };
  if (o1 == 0 && on(a, b, c)) return true;
  if (o2 == 0 && on(a, b, d)) return true;
  if (o3 == 0 && on(c, d, a)) return true;
  if (o4 == 0 && on(c, d, b)) return true;
  return false;
}

// Marks rings (indices into `rings`) whose edges intersect an edge of any ring
// other than at their shared endpoint: simplification may create such
// crossings in thin parts, and EPVH needs simple, disjoint polygons.
std::vector<uint8_t> FindIntersectingRings(const std::vector<const Ring*>& rings) {
  struct Seg {
    uint32_t ring, index;
  };
  std::vector<uint8_t> bad(rings.size(), 0);
  double minx = 1e300, miny = 1e300, maxx = -1e300, maxy = -1e300;
  size_t total = 0;
  for (const Ring* r : rings) {
    for (const auto& p : *r) {
      minx = std::min(minx, p.x());
      miny = std::min(miny, p.y());
      maxx = std::max(maxx, p.x());
      maxy = std::max(maxy, p.y());
    }
    total += r->size();
  }
  if (total == 0) return bad;
  const double cell = std::max({4.0, (maxx - minx) / 512.0, (maxy - miny) / 512.0});
  const int gw = int((maxx - minx) / cell) + 1, gh = int((maxy - miny) / cell) + 1;
  std::unordered_map<int64_t, std::vector<Seg>> grid;
  grid.reserve(total * 2);
  for (uint32_t ri = 0; ri < rings.size(); ++ri) {
    const Ring& r = *rings[ri];
    for (uint32_t i = 0; i < r.size(); ++i) {
      const auto& a = r[i];
      const auto& b = r[(i + 1) % r.size()];
      const int x0 = int((std::min(a.x(), b.x()) - minx) / cell), x1 = int((std::max(a.x(), b.x()) - minx) / cell);
      const int y0 = int((std::min(a.y(), b.y()) - miny) / cell), y1 = int((std::max(a.y(), b.y()) - miny) / cell);
      for (int y = y0; y <= y1; ++y) {
        for (int x = x0; x <= x1; ++x) grid[int64_t(y) * gw + x].push_back({ri, i});
      }
    }
  }
  (void)gh;
  for (auto& [key, segs] : grid) {
    for (size_t s = 0; s < segs.size(); ++s) {
      for (size_t t = s + 1; t < segs.size(); ++t) {
        const Seg A = segs[s], B = segs[t];
        if (bad[A.ring] && bad[B.ring]) continue;
        const Ring& ra = *rings[A.ring];
        const Ring& rb = *rings[B.ring];
        if (A.ring == B.ring) {
          const size_t n = ra.size();
          if (A.index == B.index || (A.index + 1) % n == B.index || (B.index + 1) % n == A.index) continue;
        }
        if (SegmentsIntersect(ra[A.index], ra[(A.index + 1) % ra.size()], rb[B.index],
                              rb[(B.index + 1) % rb.size()])) {
          bad[A.ring] = bad[B.ring] = 1;
        }
      }
    }
  }
  return bad;
}

}  // namespace

std::vector<bool> BorderEdges(const Ring& ring, int width, int height, double tol) {
  const size_t n = ring.size();
  std::vector<bool> out(n, false);
  auto sides = [&](const Eigen::Vector2d& p) {
    int m = 0;
    if (std::abs(p.x() + 0.5) <= tol) m |= 1;
    if (std::abs(p.x() - (width - 0.5)) <= tol) m |= 2;
    if (std::abs(p.y() + 0.5) <= tol) m |= 4;
    if (std::abs(p.y() - (height - 0.5)) <= tol) m |= 8;
    return m;
  };
  // Adjacent border lines (a corner cut) count too: the chord from the left to
  // the top border hugs the image corner, outside what the camera resolves.
  auto adjacent = [](int a, int b) {
    if (a & b) return true;
    const bool ax = a & 3, ay = a & 12, bx = b & 3, by = b & 12;
    return (ax && by) || (ay && bx);
  };
  for (size_t i = 0; i < n; ++i) {
    const int a = sides(ring[i]), b = sides(ring[(i + 1) % n]);
    out[i] = a && b && adjacent(a, b);
  }
  return out;
}

Result<Contours> ExtractContours(const ImageView& mask, const ContourOptions& options) {
  HC_RETURN_IF_ERROR(options.Validate());
  if (mask.empty()) return InvalidArgumentError("ExtractContours: empty mask");
  if (mask.channels < 1) return InvalidArgumentError("ExtractContours: bad channel count");
  Stopwatch watch;
  Contours result;
  Padded padded(mask, options.threshold);
  std::vector<RawLoop> loops = TraceCracks(padded, options.outward_offset_px, options.corner_offset_px);

  // Component of each loop and component areas (8-connected foreground).
  cv::Mat fg(padded.h(), padded.w(), CV_8U, padded.data());
  cv::Mat labels, stats, centroids;
  cv::connectedComponentsWithStats(fg, labels, stats, centroids, 8, CV_32S);
  const int* lab = labels.ptr<int>();

  std::unordered_map<int, size_t> polygon_of_label;
  std::vector<int> outer_label;
  std::vector<std::vector<const RawLoop*>> holes_of;
  std::vector<const RawLoop*> outers;
  for (const RawLoop& loop : loops) {
    result.summary.raw_vertices += loop.points.size();
    if (loop.crack_area <= 0) continue;
    const int label = lab[loop.left_pixel];
    if (stats.at<int>(label, cv::CC_STAT_AREA) < options.min_component_area_px) {
      ++result.summary.dropped_components;
      continue;
    }
    polygon_of_label[label] = outers.size();
    outers.push_back(&loop);
    holes_of.emplace_back();
  }
  for (const RawLoop& loop : loops) {
    if (loop.crack_area >= 0) continue;
    const auto it = polygon_of_label.find(lab[loop.left_pixel]);
    if (it == polygon_of_label.end()) continue;  // hole of a dropped component
    if (-loop.crack_area < options.min_hole_area_px) {
      ++result.summary.dropped_holes;
      continue;
    }
    holes_of[it->second].push_back(&loop);
  }

  // Simplify every ring, then re-simplify with finer tolerances the rings that
  // make the silhouette non-simple (thin parts, touching objects).
  struct RingRef {
    const RawLoop* raw;
    Ring ring;
    double tol;
  };
  std::vector<RingRef> refs;
  std::vector<std::pair<size_t, size_t>> ring_owner;  // (polygon, 0 = outer / k+1 = hole k)
  for (size_t p = 0; p < outers.size(); ++p) {
    refs.push_back({outers[p], {}, options.simplify_tolerance_px});
    ring_owner.push_back({p, 0});
    for (size_t h = 0; h < holes_of[p].size(); ++h) {
      refs.push_back({holes_of[p][h], {}, options.simplify_tolerance_px});
      ring_owner.push_back({p, h + 1});
    }
  }
  // Inward tolerance: a fixed share of the (possibly refined) tolerance.
  const double in_share = options.simplify_tolerance_px > 0
                              ? std::min(1.0, options.simplify_inward_px / options.simplify_tolerance_px)
                              : 1.0;
  const double corner_share = options.simplify_tolerance_px > 0
                                  ? std::min(1.0, options.corner_inward_px / options.simplify_tolerance_px)
                                  : 1.0;
  auto simplify = [&](const RingRef& r) {
    const bool corners = options.corner_offset_px > 0;
    return Simplify(r.raw->points, r.tol, in_share * r.tol, options.contain_traced, mask.width, mask.height,
                    options.keep_background_outside ? &r.raw->background : nullptr, options.background_margin_px,
                    corners ? &r.raw->corner : nullptr, corner_share * r.tol);
  };
  for (auto& r : refs) r.ring = simplify(r);
  for (int round = 0; round < 8; ++round) {
    std::vector<const Ring*> ptrs;
    for (auto& r : refs) ptrs.push_back(&r.ring);
    const std::vector<uint8_t> bad = FindIntersectingRings(ptrs);
    bool any = false;
    for (size_t i = 0; i < refs.size(); ++i) {
      if (!bad[i] || refs[i].tol == 0.0) continue;
      any = true;
      ++result.summary.refined_rings;
      refs[i].tol = round >= 6 ? 0.0 : refs[i].tol * 0.5;
      refs[i].ring = simplify(refs[i]);
    }
    if (!any) break;
  }

  result.silhouette.resize(outers.size());
  for (size_t i = 0; i < refs.size(); ++i) {
    auto [p, k] = ring_owner[i];
    if (k == 0) {
      result.silhouette[p].outer = std::move(refs[i].ring);
    } else {
      result.silhouette[p].holes.push_back(std::move(refs[i].ring));
    }
  }
  for (auto& poly : result.silhouette) {
    poly.Orient();
    result.summary.holes += poly.holes.size();
    result.summary.vertices += poly.VertexCount();
    for (bool b : BorderEdges(poly.outer, mask.width, mask.height)) result.summary.border_edges += b;
  }
  result.summary.components = result.silhouette.size();
  result.summary.ms = watch.ElapsedMs();
  return result;
}

Result<Contours> ExtractContours(const cv::Mat& mask, const ContourOptions& options) {
  if (mask.empty()) return InvalidArgumentError("ExtractContours: empty mask");
  if (mask.depth() != CV_8U) return InvalidArgumentError("ExtractContours: mask must be 8-bit");
  ImageView view{mask.data, mask.cols, mask.rows, mask.channels(), mask.step[0]};
  return ExtractContours(view, options);
}

}  // namespace hullcast::recon
