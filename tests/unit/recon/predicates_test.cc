#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "recon/predicates.h"

namespace hullcast::recon {
namespace {

TEST(Orient2d, SignsOfSimpleTriangles) {
  EXPECT_EQ(Orient2dSign(0, 0, 1, 0, 0, 1), 1);
  EXPECT_EQ(Orient2dSign(0, 0, 0, 1, 1, 0), -1);
  EXPECT_EQ(Orient2dSign(0, 0, 1, 1, 2, 2), 0);
}

// Points on a line through (0.5, 0.5) with slope 1, perturbed by one ulp: the
// naive determinant gets the sign wrong often; the exact predicate must agree
// with exact rational arithmetic (here: points exactly on y = x are collinear,
// nextafter moves them off it by a known side).
TEST(Orient2d, NearlyCollinearPointsAreExact) {
  const double a = 0.5, b = 12.0, c = 24.0;
  for (int i = 0; i < 64; ++i) {
    const double x = a + i * std::ldexp(1.0, -53);
    EXPECT_EQ(Orient2dSign(x, x, b, b, c, c), 0);
    const double y_up = std::nextafter(x, 1e9);
    EXPECT_EQ(Orient2dSign(x, y_up, b, b, c, c), 1) << i;  // above the line: counter-clockwise
    const double y_dn = std::nextafter(x, -1e9);
    EXPECT_EQ(Orient2dSign(x, y_dn, b, b, c, c), -1) << i;
  }
}

TEST(Orient2d, AntisymmetricUnderSwaps) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < 10000; ++i) {
    const double t = u(rng);
    // Nearly collinear triples along a random direction.
    const double ax = u(rng), ay = u(rng), dx = u(rng), dy = u(rng);
    const double bx = ax + dx, by = ay + dy, cx = ax + t * dx, cy = ay + t * dy;
    const int s = Orient2dSign(ax, ay, bx, by, cx, cy);
    EXPECT_EQ(Orient2dSign(bx, by, ax, ay, cx, cy), -s);
    EXPECT_EQ(Orient2dSign(bx, by, cx, cy, ax, ay), s);
  }
}

}  // namespace
}  // namespace hullcast::recon
