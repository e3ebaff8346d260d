// Exact-sign geometric predicates (Shewchuk, "Adaptive Precision Floating-Point
// Arithmetic and Fast Robust Geometric Predicates", 1997). EPVH makes its
// combinatorial decisions (which side of a contour edge a projected point lies,
// whether two projected segments cross) with these, so the same question always
// gets the same answer and the hull's edge graph stays consistent.
#pragma once

#include <Eigen/Core>

namespace hullcast::recon {

// Sign of the determinant | ax-cx  ay-cy ; bx-cx  by-cy |: +1 when a, b, c turn
// counter-clockwise in (x, y) as stored (positive shoelace area), -1 clockwise,
// 0 exactly collinear. A floating-point filter answers almost every call; the
// rest are decided exactly with error-free products and expansion sums.
int Orient2dSign(double ax, double ay, double bx, double by, double cx, double cy);

inline int Orient2dSign(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
  return Orient2dSign(a.x(), a.y(), b.x(), b.y(), c.x(), c.y());
}

}  // namespace hullcast::recon
