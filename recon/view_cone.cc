#include "recon/view_cone.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "recon/contours.h"

namespace hullcast::recon {
namespace {

// Position along the boundary of the rectangle [x0, x0 + W] × [y0, y0 + H],
// increasing in the direction a hole runs (negative orientation,
// core/polygon.h): down the left side, right along the bottom, up the right
// side, left along the top. Range [0, 2(W+H)).
struct BorderParam {
  double x0, y0, W, H;
  double Perimeter() const { return 2 * (W + H); }
  double Of(const Eigen::Vector2d& p) const {
    const double x = std::clamp(p.x() - x0, 0.0, W), y = std::clamp(p.y() - y0, 0.0, H);
    const double dl = x, db = H - y, dr = W - x, dt = y;  // distances to each side
    const double m = std::min({dl, db, dr, dt});
    double s;
    if (m == dl) {
      s = y;
    } else if (m == db) {
      s = H + x;
    } else if (m == dr) {
      s = H + W + (H - y);
    } else {
      s = 2 * H + W + (W - x);
    }
    return s >= Perimeter() ? s - Perimeter() : s;
  }
  Eigen::Vector2d At(double s) const {
    const double P = Perimeter();
    s = std::fmod(std::fmod(s, P) + P, P);
    if (s <= H) return {x0, y0 + s};
    if (s <= H + W) return {x0 + s - H, y0 + H};
    if (s <= 2 * H + W) return {x0 + W, y0 + H - (s - H - W)};
    return {x0 + W - (s - 2 * H - W), y0};
  }
};

// Appends the boundary of `bp` from parameter s0 forwards to s1 (exclusive of
// both ends): the corners in between, and intermediate points every `step`
// pixels inside `image` when the border will be undistorted (curved then).
void AppendBorder(const BorderParam& bp, double s0, double s1, double step, const BorderParam& image, Ring& out) {
  const double P = bp.Perimeter();
  double len = s1 - s0;
  if (len < 0) len += P;
  const double corners[4] = {0, bp.H, bp.H + bp.W, 2 * bp.H + bp.W};
  std::vector<double> at;
  for (double c : corners) {
    double d = c - s0;
    if (d < 0) d += P;
    if (d > 0 && d < len) at.push_back(d);
  }
  if (step > 0) {
    for (double d = step; d < len; d += step) {
      const Eigen::Vector2d q = bp.At(s0 + d);
      if (q.x() >= image.x0 && q.x() <= image.x0 + image.W && q.y() >= image.y0 && q.y() <= image.y0 + image.H)
        at.push_back(d);
    }
  }
  std::sort(at.begin(), at.end());
  for (double d : at) out.push_back(bp.At(s0 + d));
}

// Which image border lines (bit mask: left 1, right 2, top 4, bottom 8) a
// point lies on, as recon/contours.h BorderEdges decides.
int Sides(const Eigen::Vector2d& p, int W, int H, double tol) {
  int m = 0;
  if (std::abs(p.x() + 0.5) <= tol) m |= 1;
  if (std::abs(p.x() - (W - 0.5)) <= tol) m |= 2;
  if (std::abs(p.y() + 0.5) <= tol) m |= 4;
  if (std::abs(p.y() - (H - 0.5)) <= tol) m |= 8;
  return m;
}

// Simulation of simplicity, geometrically: contour vertices sit on a lattice
// (crack midpoints, image corners), so rays of different cameras meet exactly
// more often than chance (e.g. coplanar centres, points on an epipolar line). A
// deterministic sub-micro-pixel offset per vertex (seeded by the camera and
// the vertex's face index) removes those coincidences without visible change.
void Jitter(Ring& ring, uint32_t camera_index, uint32_t first_face, double px) {
  if (!(px > 0)) return;
  for (size_t k = 0; k < ring.size(); ++k) {
    uint64_t h = (uint64_t(camera_index) * 0x9E3779B97F4A7C15ull) ^ (uint64_t(first_face + k) * 0xBF58476D1CE4E5B9ull);
    h ^= h >> 31;
    h *= 0x94D049BB133111EBull;
    h ^= h >> 29;
    const double jx = (double(h & 0xFFFFF) / double(0xFFFFF) - 0.5) * 2 * px;
    const double jy = (double((h >> 20) & 0xFFFFF) / double(0xFFFFF) - 0.5) * 2 * px;
    ring[k] += Eigen::Vector2d(jx, jy);
  }
}

// A hole must lie inside its outer ring (core/polygon.h). One that does not
// (an invalid silhouette) would turn the cone inside out around it: walks then
// run through empty space. Sampled vertices decide.
bool HoleInsideOuter(const Ring& outer, const Ring& hole) {
  PolygonWithHoles outer_only;
  outer_only.outer = outer;
  const size_t step = std::max<size_t>(1, hole.size() / 8);
  for (size_t k = 0; k < hole.size(); k += step) {
    if (!Contains(outer_only, hole[k])) return false;
  }
  return true;
}

// Calls fn(ring, outer) for every ring of the silhouette with at least three
// points (each polygon's outer ring, then its holes); a hole that is not inside
// its outer ring is ignored and counted in `invalid_holes`.
template <typename Fn>
void ForEachUsableRing(const Silhouette& silhouette, size_t& invalid_holes, Fn&& fn) {
  for (const PolygonWithHoles& poly : silhouette) {
    for (size_t r = 0; r <= poly.holes.size(); ++r) {
      const Ring& src = r == 0 ? poly.outer : poly.holes[r - 1];
      if (src.size() < 3) continue;
      if (r > 0 && poly.outer.size() >= 3 && !HoleInsideOuter(poly.outer, src)) {
        ++invalid_holes;
        continue;
      }
      fn(src, r == 0);
    }
  }
}

// Why these rings (issue 4). A camera constrains only what it sees: a point X
// is outside camera k's cone iff it lies in front of k (depth > 0) and projects
// inside the image onto background (voxel carving's rule). With B_k the
// in-image background (image rectangle minus the silhouettes), k's cone is the
// complement of the bounded cone cone⁺(B_k) = {X : depth > 0, π(X) ∈ B_k}:
// behind the camera is inside, beyond the image is inside. Its boundary is the
// lateral surface over ∂B_k only: the contours, plus the image-rectangle
// pieces where background meets the border. So frustum-plane faces appear
// only where the hull really leaves k's view, and a silhouette cut by the
// border has no face on its border run (METHODS.md). Such a view returns the
// rings of ∂B_k with `complement` set: background regions as holes (the
// background on the right of each), islands (silhouettes that do not touch the
// border) with their holes; recon/epvh.cc treats depth ≤ 0 and everything
// outside the rings as inside (no margin box, whose faces on the camera plane
// no cone would generate). An empty view carves its frustum: B_k is the image.
//
// A view that sees every object whole (non-empty, no silhouette touching its
// border) keeps its plain silhouette cone, bounded and in front of the camera:
// that is what bounds the hull. The intersection of complement cones alone is
// unbounded (above and below a ring of cameras lies space no camera sees),
// and EPVH needs a bounded polyhedron. Assumption (documented in
// recon/epvh.h): a view that sees some object whole sees all of them.
ViewCone FrustumCone(const Camera& camera, const Silhouette& silhouette, uint32_t camera_index, uint32_t first_face,
                     const EpvhOptions& opt) {
  ViewCone cone;
  const bool empty = VertexCount(silhouette) == 0;
  if (empty && opt.skip_empty_views) {
    cone.constrains = false;
    return cone;
  }
  const bool distorted = !camera.distortion.IsZero();
  const int W = camera.width, H = camera.height;
  const bool has_image = W > 0 && H > 0;
  const BorderParam image{-0.5, -0.5, double(W), double(H)};
  int touched = 0;  // image sides a silhouette is cut by
  const double border_step = distorted ? 16.0 : 0.0;

  // Rings in distorted pixel coordinates, before undistortion and jitter.
  std::vector<Ring> rings;
  struct Chain {
    Ring points;         // a run of non-border edges, from border to border
    double s_start = 0, s_end = 0;
  };
  std::vector<Chain> chains;
  bool covers_image = false;  // a silhouette ring runs along the whole border
  ForEachUsableRing(silhouette, cone.invalid_holes, [&](const Ring& src, bool outer) {
    Ring ring = src;
    if ((SignedArea(ring) > 0) != outer) Reverse(ring);
    std::vector<bool> border(ring.size(), false);
    if (outer && has_image) border = BorderEdges(ring, W, H, opt.border_tolerance_px);
    const size_t m = ring.size();
    size_t nborder = 0;
    for (size_t k = 0; k < m; ++k) {
      if (!border[k]) continue;
      ++nborder;
      touched |= Sides(ring[k], W, H, opt.border_tolerance_px) | Sides(ring[(k + 1) % m], W, H, opt.border_tolerance_px);
    }
    cone.border_edges += nborder;
    if (nborder == 0) {
      rings.push_back(std::move(ring));
      return;
    }
    if (nborder == m) {
      // Border edges only: the ring follows the border all round (the
      // object fills the image), or cuts a corner (a sliver the camera
      // does not resolve). Either way no background lies on its inside.
      covers_image |= SignedArea(ring) > 0.5 * W * H;
      return;
    }
    // Runs of non-border edges; each starts and ends on the border.
    size_t k0 = 0;
    while (!border[(k0 + m - 1) % m] || border[k0]) k0 = (k0 + 1) % m;  // first edge of a run
    for (size_t n = 0; n < m;) {
      const size_t k = (k0 + n) % m;
      if (border[k]) {
        ++n;
        continue;
      }
      Chain ch;
      size_t e = k;
      ch.points.push_back(ring[k]);
      while (!border[e % m] && n < m) {
        ch.points.push_back(ring[(e + 1) % m]);
        ++e;
        ++n;
      }
      chains.push_back(std::move(ch));
    }
  });

  // Complement cone: the view is empty or cut by its border. Otherwise the
  // plain silhouette cone (the rings collected above, all inside the image).
  cone.complement = has_image && (empty || touched != 0 || covers_image);
  // Background rings (background on the right of each, i.e. holes): a chain
  // in the silhouette's own direction (foreground on its left), then the image
  // border forwards (the outside on its left) to the start of the nearest
  // chain, and so on until the ring closes.
  if (cone.complement && !covers_image) {
    if (chains.empty()) {
      Ring rect;
      AppendBorder(image, 0, image.Perimeter(), border_step, image, rect);
      rect.insert(rect.begin(), image.At(0));
      rings.push_back(std::move(rect));
    } else {
      for (Chain& ch : chains) {
        ch.s_start = image.Of(ch.points.front());
        ch.s_end = image.Of(ch.points.back());
      }
      std::vector<bool> used(chains.size(), false);
      for (size_t c0 = 0; c0 < chains.size(); ++c0) {
        if (used[c0]) continue;
        Ring hole;
        size_t c = c0;
        for (size_t guard = 0; guard <= chains.size(); ++guard) {
          used[c] = true;
          hole.insert(hole.end(), chains[c].points.begin(), chains[c].points.end());
          // The chain start nearest forwards along the rectangle.
          size_t best = c0;
          double best_d = std::numeric_limits<double>::infinity();
          for (size_t d = 0; d < chains.size(); ++d) {
            double dist = chains[d].s_start - chains[c].s_end;
            if (dist < 0) dist += image.Perimeter();
            if (dist < best_d) {
              best_d = dist;
              best = d;
            }
          }
          AppendBorder(image, chains[c].s_end, chains[c].s_end + best_d, border_step, image, hole);
          c = best;
          if (used[c]) break;
        }
        rings.push_back(std::move(hole));
      }
    }
  }
  if (distorted) {
    for (auto& ring : rings) {
      for (auto& p : ring) p = camera.UndistortPixel(p);
    }
  }

  uint32_t next_face = first_face;
  for (size_t i = 0; i < rings.size(); ++i) {
    Ring& ring = rings[i];
    Jitter(ring, camera_index, next_face, opt.jitter_px);
    // Drop repeated points; keep the orientation the ring was built with.
    Ring clean;
    for (const auto& p : ring) {
      if (clean.empty() || (p - clean.back()).squaredNorm() > 0) clean.push_back(p);
    }
    while (clean.size() > 1 && clean.front() == clean.back()) clean.pop_back();
    if (clean.size() < 3) continue;
    next_face += uint32_t(clean.size());
    cone.rings.push_back(std::move(clean));
  }
  // No background in view (the object fills the image): constrains nothing.
  if (cone.complement && cone.rings.empty()) cone.constrains = false;
  return cone;
}

// Border runs pushed out perpendicular to the border over their own span
// (EpvhOptions::free_outside_image = false).
ViewCone PushedOutCone(const Camera& camera, const Silhouette& silhouette, uint32_t camera_index, uint32_t first_face,
                       const EpvhOptions& opt) {
  ViewCone cone;
  if (VertexCount(silhouette) == 0) {
    cone.constrains = !opt.skip_empty_views;  // constraining with no faces: the hull is empty
    return cone;
  }
  const bool distorted = !camera.distortion.IsZero();
  const double margin = opt.border_margin * std::max(camera.width, camera.height);
  const int W = camera.width, H = camera.height;
  uint32_t next_face = first_face;
  ForEachUsableRing(silhouette, cone.invalid_holes, [&](const Ring& src, bool outer) {
    const bool want_positive = outer;
    Ring ring = src;
    std::vector<bool> border(ring.size(), false);
    if (outer && W > 0 && H > 0) border = BorderEdges(ring, W, H, opt.border_tolerance_px);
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
    Jitter(ring, camera_index, next_face, opt.jitter_px);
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
    if (clean.size() < 3) return;
    if ((SignedArea(clean) > 0) != want_positive) Reverse(clean);
    next_face += uint32_t(clean.size());
    cone.rings.push_back(std::move(clean));
  });
  return cone;
}

}  // namespace

ViewCone BuildViewCone(const Camera& camera, const Silhouette& silhouette, uint32_t camera_index,
                       uint32_t first_face, const EpvhOptions& opt) {
  return opt.free_outside_image ? FrustumCone(camera, silhouette, camera_index, first_face, opt)
                                : PushedOutCone(camera, silhouette, camera_index, first_face, opt);
}

size_t DropUnseenComponents(const std::vector<Camera>& cameras, TriangleMesh& mesh, double inset_px) {
  const size_t nv = mesh.num_vertices();
  if (mesh.faces.empty()) return 0;
  std::vector<uint32_t> parent(nv);
  for (uint32_t i = 0; i < nv; ++i) parent[i] = i;
  auto find = [&](uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (const Triangle& t : mesh.faces) {
    parent[find(t[0].value)] = find(t[1].value);
    parent[find(t[1].value)] = find(t[2].value);
  }
  auto seen = [&](const Eigen::Vector3d& X) {
    for (const Camera& cam : cameras) {
      const auto q = cam.ProjectPinhole(X);
      if (!q) continue;
      // Far outside the image the distortion polynomial means nothing.
      if (std::abs(q->x() - 0.5 * cam.width) > 2.0 * cam.width || std::abs(q->y() - 0.5 * cam.height) > 2.0 * cam.height)
        continue;
      const auto p = cam.Project(X);
      if (p && p->x() > -0.5 + inset_px && p->y() > -0.5 + inset_px && p->x() < cam.width - 0.5 - inset_px &&
          p->y() < cam.height - 0.5 - inset_px)
        return true;
    }
    return false;
  };
  std::vector<uint8_t> root_seen(nv, 0);
  for (uint32_t v = 0; v < nv; ++v) {
    const uint32_t r = find(v);
    if (!root_seen[r] && seen(mesh.positions[v])) root_seen[r] = 1;
  }
  for (const Triangle& t : mesh.faces) {
    const uint32_t r = find(t[0].value);
    if (root_seen[r]) continue;
    const Eigen::Vector3d c =
        (mesh.positions[t[0].value] + mesh.positions[t[1].value] + mesh.positions[t[2].value]) / 3.0;
    if (seen(c)) root_seen[r] = 1;
  }
  size_t dropped = 0;
  std::vector<uint8_t> counted(nv, 0);
  for (uint32_t v = 0; v < nv; ++v) {
    const uint32_t r = find(v);
    if (!root_seen[r] && !counted[r]) {
      counted[r] = 1;
      ++dropped;
    }
  }
  if (dropped == 0) return 0;
  TriangleMesh kept;
  std::vector<int32_t> remap(nv, -1);
  for (const Triangle& t : mesh.faces) {
    if (!root_seen[find(t[0].value)]) continue;
    Triangle u;
    for (int k = 0; k < 3; ++k) {
      int32_t& r = remap[t[k].value];
      if (r < 0) {
        r = int32_t(kept.positions.size());
        kept.positions.push_back(mesh.positions[t[k].value]);
      }
      u[k] = VertexId(uint32_t(r));
    }
    kept.faces.push_back(u);
  }
  mesh = std::move(kept);
  return dropped;
}

}  // namespace hullcast::recon
