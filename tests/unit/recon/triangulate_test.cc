#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "core/polygon.h"
#include "recon/triangulate.h"

namespace hullcast::recon {
namespace {

double TriangleArea(const std::vector<Eigen::Vector2d>& pts, const std::array<int, 3>& t) {
  const auto &a = pts[t[0]], &b = pts[t[1]], &c = pts[t[2]];
  return 0.5 * ((b - a).x() * (c - a).y() - (b - a).y() * (c - a).x());
}

void CheckTriangulation(const std::vector<std::vector<Eigen::Vector2d>>& rings) {
  std::vector<Eigen::Vector2d> pts;
  double area = 0;
  size_t n = 0;
  for (const auto& r : rings) {
    pts.insert(pts.end(), r.begin(), r.end());
    area += SignedArea(r);
    n += r.size();
  }
  TriangulationStats stats;
  const auto tris = TriangulatePolygon(rings, &stats);
  EXPECT_EQ(tris.size(), n - 2 + 2 * (rings.size() - 1));
  double sum = 0;
  for (const auto& t : tris) {
    const double a = TriangleArea(pts, t);
    EXPECT_GE(a, -1e-12);
    sum += a;
  }
  EXPECT_NEAR(sum, area, 1e-9 * std::abs(area));
  EXPECT_EQ(stats.forced_ears, 0u);
}

TEST(Triangulate, NonConvexPolygon) {
  // A comb: non-convex, many reflex vertices.
  std::vector<Eigen::Vector2d> comb;
  for (int i = 0; i < 6; ++i) {
    comb.emplace_back(2 * i, 0);
    comb.emplace_back(2 * i + 1, 0);
    comb.emplace_back(2 * i + 1, 5);
    comb.emplace_back(2 * i + 1.5, 5);
  }
  std::vector<Eigen::Vector2d> ring;
  ring.emplace_back(0, 0);
  for (int i = 0; i < 6; ++i) {
    ring.emplace_back(2 * i + 1, 0);
    ring.emplace_back(2 * i + 1, 4);
    ring.emplace_back(2 * i + 2, 4);
    ring.emplace_back(2 * i + 2, 0);
  }
  ring.emplace_back(13, 0);
  ring.emplace_back(13, 6);
  ring.emplace_back(0, 6);
  ASSERT_GT(SignedArea(ring), 0);
  CheckTriangulation({ring});
}

TEST(Triangulate, PolygonWithHoles) {
  std::vector<Eigen::Vector2d> outer{{0, 0}, {10, 0}, {10, 10}, {0, 10}};
  std::vector<Eigen::Vector2d> h1{{2, 2}, {2, 4}, {4, 4}, {4, 2}};
  std::vector<Eigen::Vector2d> h2{{6, 6}, {6, 8}, {8, 8}, {8, 6}};
  std::vector<Eigen::Vector2d> h3{{6, 2}, {5, 4}, {8, 3}};
  ASSERT_LT(SignedArea(h1), 0);
  ASSERT_LT(SignedArea(h3), 0);
  CheckTriangulation({outer, h1, h2, h3});
}

TEST(Triangulate, SecondHoleBridgesToTheRightCopyOfASharedVertex) {
  // An EPVH face (stress case 337): hole 2's bridge lands on the vertex that
  // hole 1's bridge already uses; it must leave from the copy on its side.
  const std::vector<std::vector<Eigen::Vector2d>> rings = {
      {{-0.31738058182825624, -0.054417404193620331}, {-0.30476401589812641, -0.032517326526064795},
       {-0.24482702921563049, -0.020561129571202281}, {-0.23278054138290252, -0.010062236330870444},
       {-0.20711419382227023, 0.31638283858406879},   {-0.21907352344785647, 0.30499205040459332},
       {-0.26026864519397908, 0.13642460402422318},   {-0.2486032272471137, 0.11847380055882217},
       {-0.26792834996894133, 0.07244865572737709},   {-0.26924733541943846, 0.099692126796805738},
       {-0.30951006552138871, 0.16197860108268258},   {-0.31304974057306073, 0.16184243632686002},
       {-0.33826321828634121, -0.062770240043632519}},
      {{-0.23427955094053443, 0.045591156168900478}, {-0.24467813076211353, 0.036370531037959966},
       {-0.25050699854201319, 0.045416552007119873}, {-0.24013842224047588, 0.054653339934639077}},
      {{-0.24598202595236618, 0.063697277754889883}, {-0.25632645882515925, 0.054444754867938018},
       {-0.262134874396589, 0.063455409718416914}, {-0.25181730456735796, 0.072725060416151607}}};
  CheckTriangulation(rings);
}

TEST(Triangulate, RandomStarPolygons) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0, 1);
  for (int it = 0; it < 200; ++it) {
    const int n = 8 + int(u(rng) * 60);
    std::vector<Eigen::Vector2d> ring;
    for (int i = 0; i < n; ++i) {
      const double a = 2 * M_PI * (i + 0.8 * u(rng)) / n;
      const double r = 1 + 4 * u(rng);
      ring.emplace_back(r * std::cos(a), r * std::sin(a));
    }
    std::vector<Eigen::Vector2d> hole;
    for (int i = 5; i >= 0; --i) hole.emplace_back(0.5 * std::cos(i * M_PI / 3), 0.5 * std::sin(i * M_PI / 3));
    CheckTriangulation({ring});
    CheckTriangulation({ring, hole});
  }
}

// A strictly convex ring takes the fan shortcut: the same triangles, in the
// same order, as ear clipping cuts (a convex ring with one vertex pushed in
// takes the general path for comparison: same count, same area).
TEST(Triangulate, ConvexFanIsEarClippingsOrderAndScratchIsReusable) {
  std::vector<Eigen::Vector2d> ring;
  for (int k = 0; k < 9; ++k) ring.emplace_back(std::cos(2 * M_PI * k / 9), std::sin(2 * M_PI * k / 9));
  const auto tris = TriangulatePolygon({ring});
  ASSERT_EQ(tris.size(), 7u);
  for (int k = 0; k < 7; ++k) EXPECT_EQ(tris[k], (std::array<int, 3>{8, k, k + 1}));
  // Flat rings with reused scratch: a square with a hole, then the 9-gon again.
  TriangulationScratch scratch;
  const std::vector<Eigen::Vector2d> flat = {{0, 0}, {4, 0}, {4, 4}, {0, 4}, {1, 1}, {1, 3}, {3, 3}, {3, 1}};
  const uint32_t start[3] = {0, 4, 8};
  std::vector<std::array<int, 3>> out;
  TriangulateRings(flat.data(), start, 2, scratch, out);
  EXPECT_EQ(out, TriangulatePolygon({{flat.begin(), flat.begin() + 4}, {flat.begin() + 4, flat.end()}}));
  EXPECT_EQ(out.size(), 8u);
  const uint32_t start9[2] = {0, 9};
  out.clear();
  TriangulateRings(ring.data(), start9, 1, scratch, out);
  EXPECT_EQ(out, tris);
  CheckTriangulation({ring});
  ring[3] *= 0.5;  // reflex vertex: general path
  CheckTriangulation({ring});
}

}  // namespace
}  // namespace hullcast::recon
