#include "recon/view_cone.h"

#include <algorithm>
#include <cmath>

#include "recon/contours.h"

namespace hullcast::recon {

ViewCone BuildViewCone(const Camera& camera, const Silhouette& silhouette, uint32_t camera_index,
                       uint32_t first_face, const EpvhOptions& opt) {
  ViewCone cone;
  if (VertexCount(silhouette) == 0) {
    cone.constrains = !opt.skip_empty_views;  // constraining with no faces: the hull is empty
    return cone;
  }
  const bool distorted = !camera.distortion.IsZero();
  const double margin = opt.border_margin * std::max(camera.width, camera.height);
  const int W = camera.width, H = camera.height;
  uint32_t next_face = first_face;
  for (const PolygonWithHoles& poly : silhouette) {
    for (size_t r = 0; r <= poly.holes.size(); ++r) {
      const Ring& src = r == 0 ? poly.outer : poly.holes[r - 1];
      if (src.size() < 3) continue;
      if (r > 0 && poly.outer.size() >= 3) {
        // A hole must lie inside its outer ring (core/polygon.h). One that
        // does not (an invalid silhouette) would turn the cone inside out
        // around it: walks then run through empty space. Sampled vertices
        // decide; the hole is ignored and counted.
        PolygonWithHoles outer_only;
        outer_only.outer = poly.outer;
        bool inside = true;
        const size_t step = std::max<size_t>(1, src.size() / 8);
        for (size_t k = 0; k < src.size() && inside; k += step) inside = Contains(outer_only, src[k]);
        if (!inside) {
          ++cone.invalid_holes;
          continue;
        }
      }
      const bool want_positive = r == 0;
      Ring ring = src;
      std::vector<bool> border(ring.size(), false);
      if (r == 0 && W > 0 && H > 0) border = BorderEdges(ring, W, H, opt.border_tolerance_px);
      std::vector<Eigen::Vector2d> outward(ring.size(), Eigen::Vector2d::Zero());
      for (size_t k = 0; k < ring.size(); ++k) {
        const auto& p = ring[k];
        const double t = opt.border_tolerance_px;
        if (std::abs(p.x() + 0.5) <= t) outward[k].x() = -1;
        if (std::abs(p.x() - (W - 0.5)) <= t) outward[k].x() = 1;
        if (std::abs(p.y() + 0.5) <= t) outward[k].y() = -1;
        if (std::abs(p.y() - (H - 0.5)) <= t) outward[k].y() = 1;
      }
      if (distorted) {
        for (auto& p : ring) p = camera.UndistortPixel(p);
      }
      if (opt.jitter_px > 0) {
        // Simulation of simplicity, geometrically: contour vertices sit on a
        // lattice (crack midpoints), so rays of different cameras meet exactly
        // more often than chance (e.g. coplanar centres, points on an epipolar
        // line). A deterministic sub-micro-pixel offset per vertex removes
        // those coincidences without visible change.
        for (size_t k = 0; k < ring.size(); ++k) {
          uint64_t h = (uint64_t(camera_index) * 0x9E3779B97F4A7C15ull) ^ (uint64_t(next_face + k) * 0xBF58476D1CE4E5B9ull);
          h ^= h >> 31;
          h *= 0x94D049BB133111EBull;
          h ^= h >> 29;
          const double jx = (double(h & 0xFFFFF) / double(0xFFFFF) - 0.5) * 2 * opt.jitter_px;
          const double jy = (double((h >> 20) & 0xFFFFF) / double(0xFFFFF) - 0.5) * 2 * opt.jitter_px;
          ring[k] += Eigen::Vector2d(jx, jy);
        }
      }
      // Push border runs outwards: b1, b1', ..., bk', bk (see recon/epvh.h).
      Ring out;
      const size_t m = ring.size();
      size_t nborder = 0;
      for (bool b : border) nborder += b;
      cone.border_edges += nborder;
      if (nborder == 0) {
        out = ring;
      } else if (nborder == m) {
        for (size_t k = 0; k < m; ++k) out.push_back(ring[k] + margin * outward[k]);
      } else {
        for (size_t k = 0; k < m; ++k) {
          const bool in_edge = border[(k + m - 1) % m];  // edge (k-1 → k) on the border
          const bool out_edge = border[k];               // edge (k → k+1) on the border
          if (!in_edge && !out_edge) {
            out.push_back(ring[k]);
          } else if (!in_edge && out_edge) {
            out.push_back(ring[k]);
            out.push_back(ring[k] + margin * outward[k]);
          } else if (in_edge && out_edge) {
            out.push_back(ring[k] + margin * outward[k]);
          } else {
            out.push_back(ring[k] + margin * outward[k]);
            out.push_back(ring[k]);
          }
        }
      }
      // Drop repeated points; orientation as required by the ring's role.
      Ring clean;
      for (const auto& p : out) {
        if (clean.empty() || (p - clean.back()).squaredNorm() > 0) clean.push_back(p);
      }
      while (clean.size() > 1 && clean.front() == clean.back()) clean.pop_back();
      if (clean.size() < 3) continue;
      if ((SignedArea(clean) > 0) != want_positive) Reverse(clean);
      next_face += uint32_t(clean.size());
      cone.rings.push_back(std::move(clean));
    }
  }
  return cone;
}

}  // namespace hullcast::recon
