#include "recon/triangulate.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "recon/predicates.h"

namespace hullcast::recon {

namespace {

using Pts = std::vector<Eigen::Vector2d>;

// Inside or on the boundary of the counter-clockwise triangle abc.
bool InTriangle(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c,
                const Eigen::Vector2d& p) {
  return Orient2dSign(a, b, p) >= 0 && Orient2dSign(b, c, p) >= 0 && Orient2dSign(c, a, p) >= 0;
}

// Splices hole `h` (indices into pts, clockwise) into `poly` through a bridge
// from the hole's rightmost vertex M to a vertex of poly visible from it.
void BridgeHole(const Pts& pts, std::vector<int>& poly, const std::vector<int>& hole) {
  size_t mi = 0;
  for (size_t i = 1; i < hole.size(); ++i) {
    const auto& p = pts[hole[i]];
    const auto& q = pts[hole[mi]];
    if (p.x() > q.x() || (p.x() == q.x() && p.y() < q.y())) mi = i;
  }
  const Eigen::Vector2d M = pts[hole[mi]];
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
  std::vector<int> out;
  out.reserve(n + hole.size() + 2);
  for (int i = 0; i <= best_vertex; ++i) out.push_back(poly[i]);
  for (size_t k = 0; k <= hole.size(); ++k) out.push_back(hole[(mi + k) % hole.size()]);
  for (size_t i = best_vertex; i < n; ++i) out.push_back(poly[i]);
  poly.swap(out);
}

}  // namespace

std::vector<std::array<int, 3>> TriangulatePolygon(const std::vector<Pts>& rings, TriangulationStats* stats) {
  std::vector<std::array<int, 3>> tris;
  if (rings.empty() || rings[0].size() < 3) return tris;
  Pts pts;
  std::vector<int> poly;
  std::vector<std::vector<int>> holes;
  for (size_t r = 0; r < rings.size(); ++r) {
    std::vector<int> idx;
    for (const auto& p : rings[r]) {
      idx.push_back(int(pts.size()));
      pts.push_back(p);
    }
    if (r == 0) {
      poly = std::move(idx);
    } else if (idx.size() >= 3) {
      holes.push_back(std::move(idx));
    }
  }
  // Rightmost holes first, so later bridges see the earlier ones as part of poly.
  std::sort(holes.begin(), holes.end(), [&](const std::vector<int>& a, const std::vector<int>& b) {
    double ax = -1e300, bx = -1e300;
    for (int i : a) ax = std::max(ax, pts[i].x());
    for (int i : b) bx = std::max(bx, pts[i].x());
    return ax > bx;
  });
  for (const auto& h : holes) BridgeHole(pts, poly, h);

  // Ear clipping on a doubly linked list.
  const int n = int(poly.size());
  std::vector<int> prev(n), next(n);
  for (int i = 0; i < n; ++i) {
    prev[i] = (i + n - 1) % n;
    next[i] = (i + 1) % n;
  }
  tris.reserve(n);
  auto is_ear = [&](int i) {
    const int a = poly[prev[i]], b = poly[i], c = poly[next[i]];
    if (Orient2dSign(pts[a], pts[b], pts[c]) <= 0) return false;
    for (int j = next[next[i]]; j != prev[i]; j = next[j]) {
      const int p = poly[j];
      if (p == a || p == b || p == c) continue;
      // Only reflex (or flat) vertices can lie inside an ear.
      if (Orient2dSign(pts[poly[prev[j]]], pts[p], pts[poly[next[j]]]) > 0) continue;
      if (InTriangle(pts[a], pts[b], pts[c], pts[p])) return false;
    }
    return true;
  };
  int remaining = n;
  int cur = 0;
  int since_last = 0;
  while (remaining > 3) {
    if (is_ear(cur)) {
      const int a = poly[prev[cur]], b = poly[cur], c = poly[next[cur]];
      if (a != b && b != c && a != c) tris.push_back({a, b, c});
      next[prev[cur]] = next[cur];
      prev[next[cur]] = prev[cur];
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
      next[prev[best]] = next[best];
      prev[next[best]] = prev[best];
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
  return tris;
}

}  // namespace hullcast::recon
