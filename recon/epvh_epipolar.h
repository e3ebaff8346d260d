// Epipolar angular index of one camera's contour edges around the epipole of
// another camera (Franco & Boyer, BMVC 2003, §3.1; METHODS.md "Exact polyhedral
// visual hull", step 1). EPVH clips the viewing ray of every contour vertex of
// camera i by the cone of camera j: the ray projects into j as a half-line from
// the epipole e (the image of camera i's centre), and the contour edges of j it
// crosses are those whose angular extent around e contains its direction.
//
// Every contour vertex of j gets one angular key per camera pair, computed
// once: the tangent of its angle to a central direction when all vertices lie
// in front of e (the usual case: "sector" keys), else a pseudo-angle in [0, 4)
// (full turn). A half-line of key k crosses edge (a, b) iff k separates the
// keys of a and b (half-open: exactly one of them is greater than k), inverted
// for the few full-turn edges whose arc passes through key 0. Two comparisons
// per candidate edge instead of two orientation predicates, and, because the
// two edges at a vertex compare the same number, the line through a vertex is
// always assigned to exactly one of them: the parity of crossings (inside /
// outside) is consistent by construction. Edges are bucketed by key range
// (uniform bins; each edge in exactly the bins its range covers, since the bin
// of a key is monotone in the key), so a ray's candidates are one bin.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace hullcast::recon::epvh {

// Monotone pseudo-angle of a direction in [0, 4) (cheaper than atan2, same order,
// and opposite directions differ by exactly 2).
inline double PseudoAngle(double dx, double dy) {
  const double s = std::abs(dx) + std::abs(dy);
  if (s == 0) return 0;
  if (dy >= 0) return dx >= 0 ? dy / s : 1 - dx / s;
  return dx < 0 ? 2 - dy / s : 3 + dx / s;
}

struct EpipolarItem {
  double ka, kb;  // keys of the edge's start and end vertices
  uint32_t face;  // global face id of the edge
  uint32_t wrap;  // full-turn keys: the edge's arc passes through key 0 (crossing test inverted)
};

struct EpipolarBins {
  bool sector = false;          // tangent keys over [lo, hi] around `centre`; else pseudo-angles
  bool epipole_inside = false;  // full-turn keys only: the epipole lies inside the polygons
  Eigen::Vector2d epipole = Eigen::Vector2d::Zero(), centre = Eigen::Vector2d::Zero();
  double lo = 0, hi = 0, scale = 0;
  int nbins = 0;
  std::vector<uint32_t> start;  // CSR over bins
  std::vector<EpipolarItem> items;

  // Key of direction d from the epipole; false when no edge can be crossed
  // (behind the sector, or outside its key range).
  bool Key(const Eigen::Vector2d& d, double& key) const {
    if (sector) {
      const double dt = centre.x() * d.x() + centre.y() * d.y();
      if (!(dt > 0)) return false;
      key = (centre.x() * d.y() - centre.y() * d.x()) / dt;
      return key >= lo && key <= hi;
    }
    key = PseudoAngle(d.x(), d.y());
    return true;
  }
  int Bin(double key) const {
    const int b = int((sector ? key - lo : key) * scale);
    return b < 0 ? 0 : b >= nbins ? nbins - 1 : b;
  }
  // The edge of `item` is crossed by the half-line of `key`.
  static bool Crosses(const EpipolarItem& item, double key) {
    return ((item.ka > key) != (item.kb > key)) != (item.wrap != 0);
  }
};

// Builds the index of the polygons with vertices `pts[k]` (edge k runs from
// pts[k] to pts[next[k]]; face id first_face + k) around `epipole` (finite, in
// the same pixel frame). Counts edges lying on a line through the epipole in
// `collinear` (degenerate; they are never crossed). `box`, when given, is the
// bounding box of pts {min x, min y, max x, max y} (the same for every
// epipole of a camera: computed once instead of once per pair).
void BuildEpipolarBins(const std::vector<Eigen::Vector2d>& pts, const std::vector<uint32_t>& next,
                       uint32_t first_face, const Eigen::Vector2d& epipole, EpipolarBins& bins, size_t& collinear,
                       const std::array<double, 4>* box = nullptr);

}  // namespace hullcast::recon::epvh
