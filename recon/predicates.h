// Exact-sign geometric predicates (Shewchuk, "Adaptive Precision Floating-Point
// Arithmetic and Fast Robust Geometric Predicates", 1997). EPVH makes its
// combinatorial decisions (which side of a contour edge a projected point lies,
// whether two projected segments cross) with these, so the same question always
// gets the same answer and the hull's edge graph stays consistent.
#pragma once

#include <cmath>

#include <Eigen/Core>

namespace hullcast::recon {

// Sign of the determinant | ax-cx  ay-cy ; bx-cx  by-cy |: +1 when a, b, c turn
// counter-clockwise in (x, y) as stored (positive shoelace area), -1 clockwise,
// 0 exactly collinear. A floating-point filter answers almost every call; the
// rest are decided exactly with error-free products and expansion sums.
//
// The filter is inline (EPVH calls this about a million times per frame); the
// exact fallback is out of line.
int Orient2dSignExact(double ax, double ay, double bx, double by, double cx, double cy);

inline int Orient2dSign(double ax, double ay, double bx, double by, double cx, double cy) {
  const double detleft = (ax - cx) * (by - cy);
  const double detright = (ay - cy) * (bx - cx);
  const double det = detleft - detright;
  // Shewchuk's ccwerrboundA = (3 + 16 eps) eps with eps = 2^-53.
  constexpr double kEps = 1.1102230246251565e-16;
  constexpr double kErrBound = (3.0 + 16.0 * kEps) * kEps;
  const double bound = kErrBound * (std::abs(detleft) + std::abs(detright));
  if (det > bound) return 1;
  if (-det > bound) return -1;
  return Orient2dSignExact(ax, ay, bx, by, cx, cy);
}

inline int Orient2dSign(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
  return Orient2dSign(a.x(), a.y(), b.x(), b.y(), c.x(), c.y());
}

}  // namespace hullcast::recon
