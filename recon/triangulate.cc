#include "recon/triangulate.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "recon/predicates.h"

namespace hullcast::recon {

namespace {

using Pts = std::vector<Eigen::Vector2d>;
using P2 = const Eigen::Vector2d*;

// Inside or on the boundary of the counter-clockwise triangle abc.
bool InTriangle(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c,
                const Eigen::Vector2d& p) {
  return Orient2dSign(a, b, p) >= 0 && Orient2dSign(b, c, p) >= 0 && Orient2dSign(c, a, p) >= 0;
}

// Splices the hole pts[hb .. hb + hn) (clockwise) into `poly` through a bridge
// from the hole's rightmost vertex M to a vertex of poly visible from it;
// `out` is working memory.
void BridgeHole(P2 pts, std::vector<int>& poly, int hb, int hn, std::vector<int>& out) {
  int mi = 0;
  for (int i = 1; i < hn; ++i) {
    const auto& p = pts[hb + i];
    const auto& q = pts[hb + mi];
    if (p.x() > q.x() || (p.x() == q.x() && p.y() < q.y())) mi = i;
  }
  const Eigen::Vector2d M = pts[hb + mi];
  // Ray M + s (1, 0): nearest crossing with an edge of poly.
  const size_t n = poly.size();
  double best_x = std::numeric_limits<double>::infinity();
  int best_vertex = -1;  // index into poly
  for (size_t i = 0; i < n; ++i) {
    const auto& a = pts[poly[i]];
    const auto& b = pts[poly[(i + 1) % n]];
    if ((a.y() > M.y()) == (b.y() > M.y())) {
      if (a.y() == M.y() && a.x() >= M.x() && a.x() < best_x) {
        best_x = a.x();
        best_vertex = int(i);
      }
      continue;
    }
    const double x = a.x() + (M.y() - a.y()) * (b.x() - a.x()) / (b.y() - a.y());
    if (x < M.x() || x >= best_x) continue;
    best_x = x;
    best_vertex = a.x() > b.x() ? int(i) : int((i + 1) % n);
  }
  if (best_vertex < 0) {
    // No crossing (degenerate input): bridge to the nearest vertex.
    double bd = std::numeric_limits<double>::infinity();
    for (size_t i = 0; i < n; ++i) {
      const double d = (pts[poly[i]] - M).squaredNorm();
      if (d < bd) {
        bd = d;
        best_vertex = int(i);
      }
    }
  } else {
    // Reflex vertices inside the triangle (M, I, P) may block P; take the one
    // with the smallest angle to the ray, the classic choice that is visible.
    const Eigen::Vector2d I(best_x, M.y());
    const Eigen::Vector2d P = pts[poly[best_vertex]];
    double best_angle = std::numeric_limits<double>::infinity();
    int chosen = best_vertex;
    for (size_t i = 0; i < n; ++i) {
      const auto& prev = pts[poly[(i + n - 1) % n]];
      const auto& cur = pts[poly[i]];
      const auto& next = pts[poly[(i + 1) % n]];
      if (int(i) == best_vertex || Orient2dSign(prev, cur, next) > 0) continue;
      const bool inside = Orient2dSign(M, I, P) > 0 ? InTriangle(M, I, P, cur) : InTriangle(M, P, I, cur);
      if (!inside || cur.x() < M.x()) continue;
      const Eigen::Vector2d d = cur - M;
      const double angle = std::atan2(std::abs(d.y()), d.x());
      if (angle < best_angle || (angle == best_angle && d.squaredNorm() < (pts[poly[chosen]] - M).squaredNorm())) {
        best_angle = angle;
        chosen = int(i);
      }
    }
    best_vertex = chosen;
  }
  // After earlier bridges a vertex can occur more than once in poly (both ends
  // of a bridge). The copies have the same position but different interior
  // wedges; the new bridge must leave from the copy whose wedge contains M, or
  // it crosses the earlier bridge and no ear exists later.
  {
    const int target = poly[best_vertex];
    int fallback = -1;
    for (size_t i = 0; i < n; ++i) {
      if (poly[i] != target && pts[poly[i]] != pts[target]) continue;
      const auto& p = pts[poly[(i + n - 1) % n]];
      const auto& v = pts[poly[i]];
      const auto& q = pts[poly[(i + 1) % n]];
      const int in = Orient2dSign(p, v, M), out = Orient2dSign(v, q, M);
      const bool convex = Orient2dSign(p, v, q) > 0;
      if (convex ? (in > 0 && out > 0) : (in > 0 || out > 0)) {
        best_vertex = int(i);
        fallback = -2;
        break;
      }
      if (fallback == -1 && (convex ? (in >= 0 && out >= 0) : (in >= 0 || out >= 0))) fallback = int(i);
    }
    if (fallback >= 0) best_vertex = fallback;
  }
  out.clear();
  for (int i = 0; i <= best_vertex; ++i) out.push_back(poly[i]);
  for (int k = 0; k <= hn; ++k) out.push_back(hb + (mi + k) % hn);
  for (size_t i = best_vertex; i < n; ++i) out.push_back(poly[i]);
  poly.swap(out);
}

}  // namespace

std::vector<std::array<int, 3>> TriangulatePolygon(const std::vector<Pts>& rings, TriangulationStats* stats) {
  std::vector<std::array<int, 3>> tris;
  if (rings.empty() || rings[0].size() < 3) return tris;
  Pts pts;
  std::vector<uint32_t> start{0};
  for (const Pts& r : rings) {
    pts.insert(pts.end(), r.begin(), r.end());
    start.push_back(uint32_t(pts.size()));
  }
  TriangulationScratch scratch;
  TriangulateRings(pts.data(), start.data(), rings.size(), scratch, tris, stats);
  return tris;
}

void TriangulateRings(P2 pts, const uint32_t* ring_start, size_t rings, TriangulationScratch& s,
                      std::vector<std::array<int, 3>>& tris, TriangulationStats* stats) {
  if (rings == 0 || ring_start[1] - ring_start[0] < 3) return;
  std::vector<int>& poly = s.poly;
  poly.clear();
  for (uint32_t i = ring_start[0]; i < ring_start[1]; ++i) poly.push_back(int(i));
  s.holes.clear();
  for (size_t r = 1; r < rings; ++r) {
    if (ring_start[r + 1] - ring_start[r] >= 3) s.holes.push_back(int(r));
  }
  if (s.holes.empty()) {
    // Strictly convex ring: every vertex is an ear and the clipping below
    // cuts the fan (n-1, k, k+1), k = 0 .. n-3, in this order; checking each
    // fan triangle too makes the shortcut exact (all-left-turn rings that
    // wind more than once take the general path).
    const int n = int(poly.size());
    const int b = poly[0];
    bool convex = true;
    for (int i = 0; i < n && convex; ++i) {
      convex = Orient2dSign(pts[b + (i + n - 1) % n], pts[b + i], pts[b + (i + 1) % n]) > 0;
    }
    for (int k = 1; k + 2 < n && convex; ++k) convex = Orient2dSign(pts[b + n - 1], pts[b + k], pts[b + k + 1]) > 0;
    if (convex) {
      for (int k = 0; k + 2 < n; ++k) tris.push_back({b + n - 1, b + k, b + k + 1});
      return;
    }
  }
  // Rightmost holes first, so later bridges see the earlier ones as part of poly.
  s.hole_max_x.assign(rings, -1e300);
  for (int h : s.holes) {
    for (uint32_t i = ring_start[h]; i < ring_start[h + 1]; ++i) s.hole_max_x[h] = std::max(s.hole_max_x[h], pts[i].x());
  }
  std::sort(s.holes.begin(), s.holes.end(), [&](int a, int b) { return s.hole_max_x[a] > s.hole_max_x[b]; });
  for (int h : s.holes) BridgeHole(pts, poly, int(ring_start[h]), int(ring_start[h + 1] - ring_start[h]), s.bridged);

  // Ear clipping on a doubly linked list.
  const int n = int(poly.size());
  std::vector<int>& prev = s.prev;
  std::vector<int>& next = s.next;
  prev.resize(n);
  next.resize(n);
  for (int i = 0; i < n; ++i) {
    prev[i] = (i + n - 1) % n;
    next[i] = (i + 1) % n;
  }
  tris.reserve(tris.size() + n);
  // convex[j]: the turn at j on the current list is strictly left (kept up to
  // date as ears are cut: only the two neighbours of a cut vertex change), so
  // each ear test reads flags instead of re-evaluating every vertex's turn;
  // `reflex` counts the vertices that are not strictly convex. The same
  // decisions as evaluating the turns afresh, so the same triangles.
  std::vector<uint8_t>& convex = s.convex;
  convex.resize(n);
  int reflex = 0;
  auto turn = [&](int j) { return Orient2dSign(pts[poly[prev[j]]], pts[poly[j]], pts[poly[next[j]]]) > 0; };
  for (int i = 0; i < n; ++i) {
    convex[i] = turn(i);
    reflex += !convex[i];
  }
  auto update = [&](int j) {
    const uint8_t c = turn(j);
    reflex += int(convex[j]) - int(c);
    convex[j] = c;
  };
  auto is_ear = [&](int i) {
    if (!convex[i]) return false;
    // Only reflex (or flat) vertices can lie inside an ear.
    if (reflex == 0) return true;
    const int a = poly[prev[i]], b = poly[i], c = poly[next[i]];
    const Eigen::Vector2d &pa = pts[a], &pb = pts[b], &pc = pts[c];
    // A point outside the closed bounding box of the ear is outside the ear
    // (exact comparisons), so the three orientations are skipped for it.
    const double x0 = std::min({pa.x(), pb.x(), pc.x()}), x1 = std::max({pa.x(), pb.x(), pc.x()});
    const double y0 = std::min({pa.y(), pb.y(), pc.y()}), y1 = std::max({pa.y(), pb.y(), pc.y()});
    for (int j = next[next[i]]; j != prev[i]; j = next[j]) {
      if (convex[j]) continue;
      const int p = poly[j];
      if (p == a || p == b || p == c) continue;
      const Eigen::Vector2d& pp = pts[p];
      if (pp.x() < x0 || pp.x() > x1 || pp.y() < y0 || pp.y() > y1) continue;
      if (InTriangle(pa, pb, pc, pp)) return false;
    }
    return true;
  };
  // Unlinks vertex j (an ear, or a forced cut) and refreshes its neighbours' turns.
  auto cut = [&](int j) {
    reflex -= !convex[j];
    next[prev[j]] = next[j];
    prev[next[j]] = prev[j];
    update(prev[j]);
    update(next[j]);
  };
  int remaining = n;
  int cur = 0;
  int since_last = 0;
  while (remaining > 3) {
    if (is_ear(cur)) {
      const int a = poly[prev[cur]], b = poly[cur], c = poly[next[cur]];
      if (a != b && b != c && a != c) tris.push_back({a, b, c});
      cut(cur);
      --remaining;
      cur = next[cur];
      since_last = 0;
      continue;
    }
    cur = next[cur];
    if (++since_last > remaining) {
      // No ear in a full pass: numerically degenerate input. Cut the vertex with
      // the largest turn so the loop terminates; counted for the summary.
      int best = cur;
      double best_area = -std::numeric_limits<double>::infinity();
      for (int k = 0, j = cur; k < remaining; ++k, j = next[j]) {
        const auto& a = pts[poly[prev[j]]];
        const auto& b = pts[poly[j]];
        const auto& c = pts[poly[next[j]]];
        const double area = (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
        if (area > best_area) {
          best_area = area;
          best = j;
        }
      }
      const int a = poly[prev[best]], b = poly[best], c = poly[next[best]];
      if (a != b && b != c && a != c) tris.push_back({a, b, c});
      cut(best);
      --remaining;
      cur = next[best];
      since_last = 0;
      if (stats) ++stats->forced_ears;
    }
  }
  {
    const int a = poly[prev[cur]], b = poly[cur], c = poly[next[cur]];
    if (a != b && b != c && a != c) tris.push_back({a, b, c});
  }
}

}  // namespace hullcast::recon
