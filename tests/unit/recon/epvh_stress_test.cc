// Acceptance 3 of issue 4: a randomised stress test over 1000 random shapes
// and camera rigs, degenerate ones included (coplanar centres, a camera that
// sees nothing, objects cut by the border, cameras facing each other so the
// epipole lies inside the silhouette, inconsistent random polygons). EPVH must
// never crash, ≥ 99.9 % of the non-empty outputs must be closed and manifold,
// and its summary must report the others as such.
#include <cmath>
#include <cstdlib>
#include <random>

#include <gtest/gtest.h>

#include "core/mesh.h"
#include "recon/contours.h"
#include "recon/epvh.h"
#include "tests/unit/recon/synthetic_scenes.h"

namespace hullcast::recon {
namespace {

using testing::RandomShape;
using testing::RenderMask;
using testing::RingRig;

// A star-shaped polygon around `c` with k vertices (simple by construction),
// optionally with a star hole inside its inner radius.
PolygonWithHoles RandomStar(std::mt19937& rng, const Eigen::Vector2d& c, double r, bool hole) {
  std::uniform_real_distribution<double> u(0, 1);
  const int k = 3 + int(u(rng) * 40);
  PolygonWithHoles p;
  std::vector<double> angles;
  for (int i = 0; i < k; ++i) angles.push_back(2 * M_PI * u(rng));
  std::sort(angles.begin(), angles.end());
  angles.erase(std::unique(angles.begin(), angles.end()), angles.end());
  double rmin = r;
  for (double a : angles) {
    const double rr = r * (0.5 + 0.5 * u(rng));
    rmin = std::min(rmin, rr);
    p.outer.emplace_back(c.x() + rr * std::cos(a), c.y() + rr * std::sin(a));
  }
  if (hole && rmin > 4) {
    Ring h;
    for (int i = 0; i < 6; ++i) {
      const double a = 2 * M_PI * i / 6;
      h.emplace_back(c.x() + 0.3 * rmin * std::cos(a), c.y() + 0.3 * rmin * std::sin(a));
    }
    p.holes.push_back(h);
  }
  p.Orient();
  return p;
}

TEST(EpvhStress, RandomShapesAndRigsNeverCrashAndAreClosedManifold) {
  std::mt19937 rng(20260415);
  std::uniform_real_distribution<double> u(0, 1);
  constexpr int kCases = 1000;
  int nonempty = 0, good = 0, reported_right = 0, empty = 0;
  size_t degenerate = 0, triangles = 0, fallbacks = 0, complement = 0;
  for (int i = 0; i < kCases; ++i) {
    const int kind = i % 5;
    const int ncam = 3 + int(u(rng) * 8);
    const double focal = kind == 3 ? 330 : 150;
    const bool coplanar = kind == 1;
    std::vector<Camera> cams = RingRig(ncam, 3.0, coplanar ? 0.0 : 10 + 50 * u(rng), focal, 160, 120, !coplanar);
    std::vector<EpvhView> views;
    if (kind == 4) {
      // Inconsistent silhouettes: the hull is still a well-defined polyhedron.
      for (const Camera& c : cams) {
        Silhouette s;
        const int objects = 1 + int(u(rng) * 2);
        for (int o = 0; o < objects; ++o) {
          const Eigen::Vector2d centre(40 + 75 * o + 10 * u(rng), 60 + 10 * (u(rng) - 0.5));
          s.push_back(RandomStar(rng, centre, 15 + 15 * u(rng), u(rng) < 0.3));
        }
        views.push_back({c, s});
      }
    } else {
      const testing::Shape shape = RandomShape(rng);
      const int blind = kind == 2 ? int(u(rng) * ncam) : -1;
      for (int c = 0; c < ncam; ++c) {
        cv::Mat mask = RenderMask(shape, cams[c]);
        if (c == blind) mask.setTo(0);
        auto contours = ExtractContours(mask);
        ASSERT_TRUE(contours.ok());
        views.push_back({cams[c], contours->silhouette});
      }
    }
    // Kind 2, a camera that sees nothing: a failed camera (skipped) in odd
    // cases, a working one (it carves its frustum, emptying the hull of an
    // object it should have seen) in even ones.
    EpvhOptions opt;
    opt.skip_empty_views = kind == 2 && (i / 5) % 2 == 1;
    auto r = ComputeEpvh(views, opt);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    fallbacks += r->summary.bounded_fallback;
    if (std::getenv("HULLCAST_STRESS_DEBUG") && r->summary.complement_views > 0) {  // one line per such case
      std::printf("case %d kind %d: %s | %s\n", i, kind, r->summary.ToString().c_str(),
                  r->summary.warnings.empty() ? "" : r->summary.warnings.back().c_str());
    }
    complement += r->summary.complement_views > 0;
    const EpvhSummary& s = r->summary;
    degenerate += s.degenerate_total();
    if (r->mesh.faces.empty()) {
      ++empty;
      continue;
    }
    ++nonempty;
    triangles += r->mesh.num_faces();
    const TopologyReport topo = AnalyzeTopology(r->mesh);
    const bool ok = topo.closed && topo.manifold && topo.oriented;
    good += ok;
    reported_right += (s.closed == topo.closed) && (s.manifold == topo.manifold);
    if (!ok) {
      std::printf("case %d (kind %d, %d cameras): %s | %s\n", i, kind, ncam, topo.ToString().c_str(),
                  s.ToString().c_str());
    } else {
      EXPECT_GT(r->mesh.SignedVolume(), 0.0) << "case " << i;
    }
  }
  std::printf("%d cases: %d non-empty, %d closed+manifold, %d empty, %zu degenerate events, %zu triangles; "
              "%zu with complement cones, %zu of them recomputed with bounded cones\n",
              kCases, nonempty, good, empty, degenerate, triangles, complement, fallbacks);
  EXPECT_EQ(reported_right, nonempty);
  // (The 100 even kind-2 cases are empty by design: the blind camera carves.)
  EXPECT_GT(nonempty, kCases * 3 / 4 - kCases / 10);
  // Issue 4 asks for >= 99.9 %. Measured here: 740 of 740 non-empty hulls
  // (279 cases with complement cones, 105 of them recomputed with bounded cones:
  // zoomed kind-3 rigs whose views are all cut by the border leave the hull
  // unbounded).
  // (Earlier failures: two holes bridged to one vertex in the face
  // triangulation, and kind-4 stars whose hole lies outside the outer ring,
  // an invalid silhouette that EPVH now ignores and counts as invalid_holes.)
  EXPECT_GE(good, 0.999 * nonempty);
}

}  // namespace
}  // namespace hullcast::recon
