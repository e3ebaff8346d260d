#include "recon/predicates.h"

#include <cmath>

namespace hullcast::recon {

namespace {

// Error-free transformations: a*b = p + e and a+b = s + e exactly (the fma
// gives the rounding error of the product directly).
inline void TwoProduct(double a, double b, double& p, double& e) {
  p = a * b;
  e = std::fma(a, b, -p);
}
inline void TwoSum(double a, double b, double& s, double& e) {
  s = a + b;
  const double bv = s - a;
  const double av = s - bv;
  e = (a - av) + (b - bv);
}

// Shewchuk's GROW-EXPANSION with zero elimination: adds b to the
// non-overlapping expansion e[0..n) (increasing magnitude), returns the new length.
int GrowExpansion(double* e, int n, double b) {
  double q = b;
  int m = 0;
  for (int i = 0; i < n; ++i) {
    double s, err;
    TwoSum(q, e[i], s, err);
    if (err != 0.0) e[m++] = err;
    q = s;
  }
  if (q != 0.0 || m == 0) e[m++] = q;
  return m;
}

int ExactOrient2dSign(double ax, double ay, double bx, double by, double cx, double cy) {
  // det = ax*by - ax*cy - bx*ay + bx*cy + cx*ay - cx*by: six exact products,
  // twelve doubles, summed exactly. The sign of a non-overlapping expansion is
  // the sign of its largest (last) component.
  const double terms[6][2] = {{ax, by}, {-ax, cy}, {-bx, ay}, {bx, cy}, {cx, ay}, {-cx, by}};
  double e[16];
  int n = 0;
  for (const auto& t : terms) {
    double p, err;
    TwoProduct(t[0], t[1], p, err);
    n = GrowExpansion(e, n, err);
    n = GrowExpansion(e, n, p);
  }
  for (int i = n - 1; i >= 0; --i) {
    if (e[i] > 0) return 1;
    if (e[i] < 0) return -1;
  }
  return 0;
}

}  // namespace

int Orient2dSignExact(double ax, double ay, double bx, double by, double cx, double cy) {
  // Called by the inline filter (predicates.h) when it cannot decide.
  const double det = (ax - cx) * (by - cy) - (ay - cy) * (bx - cx);
  if (!std::isfinite(det)) return 0;
  return ExactOrient2dSign(ax, ay, bx, by, cx, cy);
}

}  // namespace hullcast::recon
