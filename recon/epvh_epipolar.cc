#include "recon/epvh_epipolar.h"

#include <algorithm>
#include <array>
#include <limits>

namespace hullcast::recon::epvh {

void BuildEpipolarBins(const std::vector<Eigen::Vector2d>& pts, const std::vector<uint32_t>& next,
                       uint32_t first_face, const Eigen::Vector2d& e, EpipolarBins& pb, size_t& collinear,
                       const std::array<double, 4>* box) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const uint32_t nf = uint32_t(pts.size());
  pb.epipole = e;
  // One bin per two edges: an edge covers about three bins at one per edge
  // (the contour sweeps the key range several times), and building the index
  // (per edge and bin covered, for every camera pair) costs more than the
  // rays' scans of the fuller bins (dino-sparse, callgrind: 0.7 M fewer
  // instructions for bins plus rays than one bin per edge; one per four
  // edges costs 1.3 M more).
  pb.nbins = int(std::clamp<uint32_t>(nf / 2, 8, 8192));
  pb.sector = false;
  pb.epipole_inside = false;
  pb.start.assign(size_t(pb.nbins) + 1, 0);
  pb.items.clear();
  if (nf == 0) return;
  thread_local std::vector<double> keys;
  keys.resize(nf);
  // Sector keys when every vertex is strictly in front of the epipole along
  // the direction to the bounding-box centre, with some margin (the tangent
  // stays well conditioned).
  double minx = kInf, miny = kInf, maxx = -kInf, maxy = -kInf;
  if (box) {
    minx = (*box)[0], miny = (*box)[1], maxx = (*box)[2], maxy = (*box)[3];
  } else {
    for (const Eigen::Vector2d& p : pts) {
      minx = std::min(minx, p.x());
      maxx = std::max(maxx, p.x());
      miny = std::min(miny, p.y());
      maxy = std::max(maxy, p.y());
    }
  }
  const Eigen::Vector2d c = Eigen::Vector2d(0.5 * (minx + maxx), 0.5 * (miny + maxy)) - e;
  if (c.norm() > 0) {
    pb.centre = c.normalized();
    double lo = kInf, hi = -kInf;
    bool ok = true;
    for (uint32_t k = 0; k < nf && ok; ++k) {
      const Eigen::Vector2d d = pts[k] - e;
      const double dt = pb.centre.x() * d.x() + pb.centre.y() * d.y();
      // dt > 1e-3 |d| without the square root.
      if (!(dt > 0 && dt * dt > 1e-6 * d.squaredNorm())) {
        ok = false;
        break;
      }
      keys[k] = (pb.centre.x() * d.y() - pb.centre.y() * d.x()) / dt;
      lo = std::min(lo, keys[k]);
      hi = std::max(hi, keys[k]);
    }
    if (ok && hi - lo < 1e3) {
      pb.sector = true;
      pb.lo = lo;
      pb.hi = hi;
      pb.scale = pb.nbins / std::max(hi - lo, 1e-300);
    }
  }
  if (!pb.sector) {
    pb.scale = pb.nbins / 4.0;
    for (uint32_t k = 0; k < nf; ++k) keys[k] = PseudoAngle(pts[k].x() - e.x(), pts[k].y() - e.y());
    // A half-line from an epipole inside the silhouette that crosses no edge
    // lies inside it (crossing-number test of the epipole itself).
    bool in = false;
    for (uint32_t k = 0; k < nf; ++k) {
      const Eigen::Vector2d& a = pts[k];
      const Eigen::Vector2d& b = pts[next[k]];
      if ((a.y() > e.y()) != (b.y() > e.y())) {
        const double x = a.x() + (e.y() - a.y()) * (b.x() - a.x()) / (b.y() - a.y());
        if (e.x() < x) in = !in;
      }
    }
    pb.epipole_inside = in;
  }
  // Bin ranges of each edge, computed once (two passes over them: count,
  // then fill). b0 > b1 marks the arc through key 0 (4): bins b1.. and ..b0.
  thread_local std::vector<std::array<int, 2>> range;
  range.resize(nf);
  thread_local std::vector<int> cover;  // +1 where an edge's bin range starts, -1 past its end
  cover.assign(size_t(pb.nbins) + 1, 0);
  for (uint32_t k = 0; k < nf; ++k) {
    const double ka = keys[k], kb = keys[next[k]];
    if (ka == kb) {
      ++collinear;  // on a line through the epipole: never crossed
      continue;
    }
    const double lo = std::min(ka, kb), hi = std::max(ka, kb);
    const int b0 = pb.Bin(lo), b1 = pb.Bin(hi);
    if (!pb.sector && hi - lo > 2.0) {
      range[k] = {b1, b0};
      ++cover[b1];  // bins b1 .. nbins - 1 and 0 .. b0
      ++cover[0];
      --cover[b0 + 1];
    } else {
      range[k] = {b0, b1};
      ++cover[b0];
      --cover[b1 + 1];
    }
  }
  // Edges per bin: prefix sums of the range ends (one step per edge, not
  // one per bin it covers), then the CSR offsets.
  for (int b = 0, covering = 0; b < pb.nbins; ++b) {
    covering += cover[b];
    pb.start[b + 1] = pb.start[b] + uint32_t(covering);
  }
  pb.items.resize(pb.start[pb.nbins]);
  thread_local std::vector<uint32_t> fill;
  fill.assign(pb.start.begin(), pb.start.end() - 1);
  for (uint32_t k = 0; k < nf; ++k) {
    const double ka = keys[k], kb = keys[next[k]];
    if (ka == kb) continue;
    const bool wrap = !pb.sector && std::abs(ka - kb) > 2.0;
    const EpipolarItem item{ka, kb, first_face + k, uint32_t(wrap)};
    const auto [r0, r1] = range[k];
    if (wrap) {
      for (int b = r0; b < pb.nbins; ++b) pb.items[fill[b]++] = item;
      for (int b = 0; b <= r1; ++b) pb.items[fill[b]++] = item;
    } else {
      for (int b = r0; b <= r1; ++b) pb.items[fill[b]++] = item;
    }
  }
}

}  // namespace hullcast::recon::epvh
