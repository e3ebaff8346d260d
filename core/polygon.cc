#include "core/polygon.h"

#include <algorithm>

namespace hullcast {

double SignedArea(const Ring& ring) {
  const size_t n = ring.size();
  if (n < 3) return 0.0;
  double a = 0.0;
  for (size_t i = 0, j = n - 1; i < n; j = i++) {
    a += ring[j].x() * ring[i].y() - ring[i].x() * ring[j].y();
  }
  return 0.5 * a;
}

bool IsPositivelyOriented(const Ring& ring) { return SignedArea(ring) > 0.0; }

void Reverse(Ring& ring) { std::reverse(ring.begin(), ring.end()); }

void PolygonWithHoles::Orient() {
  if (SignedArea(outer) < 0) Reverse(outer);
  for (Ring& h : holes) {
    if (SignedArea(h) > 0) Reverse(h);
  }
}

double PolygonWithHoles::Area() const {
  double a = std::abs(SignedArea(outer));
  for (const Ring& h : holes) a -= std::abs(SignedArea(h));
  return a;
}

size_t PolygonWithHoles::VertexCount() const {
  size_t n = outer.size();
  for (const Ring& h : holes) n += h.size();
  return n;
}

size_t VertexCount(const Silhouette& silhouette) {
  size_t n = 0;
  for (const auto& p : silhouette) n += p.VertexCount();
  return n;
}

namespace {
bool RingCrossings(const Ring& ring, const Eigen::Vector2d& p) {
  bool inside = false;
  const size_t n = ring.size();
  for (size_t i = 0, j = n - 1; i < n; j = i++) {
    const auto& a = ring[i];
    const auto& b = ring[j];
    if ((a.y() > p.y()) != (b.y() > p.y())) {
      const double x = a.x() + (p.y() - a.y()) * (b.x() - a.x()) / (b.y() - a.y());
      if (p.x() < x) inside = !inside;
    }
  }
  return inside;
}
}  // namespace

bool Contains(const PolygonWithHoles& polygon, const Eigen::Vector2d& p) {
  bool inside = RingCrossings(polygon.outer, p);
  for (const Ring& h : polygon.holes) {
    if (RingCrossings(h, p)) inside = !inside;
  }
  return inside;
}

bool Contains(const Silhouette& silhouette, const Eigen::Vector2d& p) {
  for (const auto& poly : silhouette) {
    if (Contains(poly, p)) return true;
  }
  return false;
}

}  // namespace hullcast
