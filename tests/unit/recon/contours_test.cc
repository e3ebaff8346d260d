#include <algorithm>
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "recon/contours.h"

namespace hullcast::recon {
namespace {

TEST(Contours, SquareGivesCrackMidpointPolygon) {
  cv::Mat m(20, 30, CV_8U, cv::Scalar(0));
  m(cv::Rect(5, 4, 10, 6)).setTo(255);  // x 5..14, y 4..9
  ContourOptions exact;
  exact.simplify_tolerance_px = 0;
  exact.outward_offset_px = 0;
  auto c = ExtractContours(m, exact);
  ASSERT_TRUE(c.ok());
  ASSERT_EQ(c->silhouette.size(), 1u);
  const PolygonWithHoles& p = c->silhouette[0];
  EXPECT_TRUE(p.holes.empty());
  EXPECT_GT(SignedArea(p.outer), 0);
  // Midpoints of the boundary cracks: an octagon whose straight sides lie on the
  // pixel edges and whose corners are cut by half a pixel.
  EXPECT_EQ(p.outer.size(), 8u);
  EXPECT_NEAR(p.Area(), 10.0 * 6.0 - 4 * 0.125, 1e-12);
  for (const auto& v : p.outer) {
    EXPECT_GE(v.x(), 4.5);
    EXPECT_LE(v.x(), 14.5);
    EXPECT_GE(v.y(), 3.5);
    EXPECT_LE(v.y(), 9.5);
  }
  EXPECT_EQ(c->summary.border_edges, 0u);
  // With the default 0.5 px tolerance vertices are a subset of the midpoints
  // within 0.5 px of the boundary: the area is off by at most half the perimeter.
  auto d = ExtractContours(m);
  ASSERT_TRUE(d.ok());
  EXPECT_LE(d->summary.vertices, 8u);
  EXPECT_NEAR(d->silhouette[0].Area(), 60.0, 0.5 * 32);
}

TEST(Contours, HolesAreNegativeAndBelongToTheirComponent) {
  cv::Mat m(40, 60, CV_8U, cv::Scalar(0));
  cv::rectangle(m, cv::Rect(2, 2, 20, 20), cv::Scalar(255), cv::FILLED);
  cv::rectangle(m, cv::Rect(8, 8, 6, 6), cv::Scalar(0), cv::FILLED);     // hole
  cv::circle(m, cv::Point(45, 20), 8, cv::Scalar(255), cv::FILLED);     // second object
  auto c = ExtractContours(m);
  ASSERT_TRUE(c.ok());
  ASSERT_EQ(c->silhouette.size(), 2u);
  size_t holes = 0;
  for (const auto& p : c->silhouette) {
    EXPECT_GT(SignedArea(p.outer), 0);
    for (const auto& h : p.holes) {
      EXPECT_LT(SignedArea(h), 0);
      EXPECT_TRUE(Contains(PolygonWithHoles{p.outer, {}}, h[0]));
    }
    holes += p.holes.size();
  }
  EXPECT_EQ(holes, 1u);
  EXPECT_EQ(c->summary.holes, 1u);
  // Pixel-centre membership reproduces the mask away from simplified corners.
  size_t agree = 0, total = 0;
  for (int y = 0; y < m.rows; ++y) {
    for (int x = 0; x < m.cols; ++x) {
      agree += Contains(c->silhouette, Eigen::Vector2d(x, y)) == (m.at<uint8_t>(y, x) > 127);
      ++total;
    }
  }
  EXPECT_GE(double(agree) / total, 0.995);
}

TEST(Contours, SmallComponentsAndHolesAreRemoved) {
  cv::Mat m(40, 40, CV_8U, cv::Scalar(0));
  cv::rectangle(m, cv::Rect(5, 5, 25, 25), cv::Scalar(255), cv::FILLED);
  m.at<uint8_t>(15, 15) = 0;  // 1-pixel hole
  m.at<uint8_t>(36, 36) = 255;  // 1-pixel speck
  ContourOptions opt;
  opt.min_component_area_px = 4;
  opt.min_hole_area_px = 4;
  auto c = ExtractContours(m, opt);
  ASSERT_TRUE(c.ok());
  ASSERT_EQ(c->silhouette.size(), 1u);
  EXPECT_TRUE(c->silhouette[0].holes.empty());
  EXPECT_EQ(c->summary.dropped_components, 1u);
  EXPECT_EQ(c->summary.dropped_holes, 1u);
  auto all = ExtractContours(m);
  ASSERT_TRUE(all.ok());
  EXPECT_EQ(all->silhouette.size(), 2u);
  EXPECT_EQ(all->summary.holes, 1u);
}

TEST(Contours, BorderEdgesAreMarked) {
  cv::Mat m(30, 30, CV_8U, cv::Scalar(0));
  cv::rectangle(m, cv::Rect(0, 10, 12, 8), cv::Scalar(255), cv::FILLED);  // touches x = -0.5
  auto c = ExtractContours(m);
  ASSERT_TRUE(c.ok());
  ASSERT_EQ(c->silhouette.size(), 1u);
  const Ring& r = c->silhouette[0].outer;
  const std::vector<bool> border = BorderEdges(r, 30, 30);
  size_t n = 0;
  for (size_t i = 0; i < r.size(); ++i) {
    if (!border[i]) continue;
    ++n;
    EXPECT_NEAR(r[i].x(), -0.5, 1e-9);
    EXPECT_NEAR(r[(i + 1) % r.size()].x(), -0.5, 1e-9);
  }
  EXPECT_EQ(n, 1u);
  EXPECT_EQ(c->summary.border_edges, 1u);
}

TEST(Contours, SimplificationToleranceBoundsTheError) {
  cv::Mat m(200, 200, CV_8U, cv::Scalar(0));
  cv::circle(m, cv::Point(100, 100), 70, cv::Scalar(255), cv::FILLED);
  ContourOptions fine;
  fine.simplify_tolerance_px = 0;
  ContourOptions coarse;
  coarse.simplify_tolerance_px = 2.0;
  auto a = ExtractContours(m, fine), b = ExtractContours(m), d = ExtractContours(m, coarse);
  ASSERT_TRUE(a.ok() && b.ok() && d.ok());
  EXPECT_GT(a->summary.vertices, b->summary.vertices);
  EXPECT_GT(b->summary.vertices, d->summary.vertices);
  // Every raw point lies within the tolerance of the simplified ring.
  const Ring& raw = a->silhouette[0].outer;
  const Ring& s = b->silhouette[0].outer;
  for (const auto& p : raw) {
    double best = 1e9;
    for (size_t i = 0; i < s.size(); ++i) {
      const Eigen::Vector2d u = s[i], v = s[(i + 1) % s.size()];
      const double t = std::clamp((p - u).dot(v - u) / (v - u).squaredNorm(), 0.0, 1.0);
      best = std::min(best, (u + t * (v - u) - p).norm());
    }
    EXPECT_LE(best, 0.5 + 1e-9);
  }
  EXPECT_NEAR(b->silhouette[0].Area(), double(cv::countNonZero(m)), 0.5 * 2 * M_PI * 70);
}

// Signed distance from p to the boundary of a ring: positive inside.
double SignedDistance(const Ring& r, const Eigen::Vector2d& p) {
  double best = 1e300;
  for (size_t i = 0; i < r.size(); ++i) {
    const Eigen::Vector2d u = r[i], v = r[(i + 1) % r.size()];
    const double t = std::clamp((p - u).dot(v - u) / (v - u).squaredNorm(), 0.0, 1.0);
    best = std::min(best, (u + t * (v - u) - p).norm());
  }
  return Contains(PolygonWithHoles{r, {}}, p) ? best : -best;
}

TEST(Contours, OutwardOffsetMovesCrackMidpointsTowardsTheBackground) {
  cv::Mat m(20, 30, CV_8U, cv::Scalar(0));
  m(cv::Rect(5, 4, 10, 6)).setTo(255);
  ContourOptions o;
  o.simplify_tolerance_px = 0;
  o.outward_offset_px = 0.3;
  auto c = ExtractContours(m, o);
  ASSERT_TRUE(c.ok());
  ASSERT_EQ(c->silhouette.size(), 1u);
  // The octagon's sides 0.3 px beyond the pixel edges, its corners cut by legs
  // of 0.5 + 0.3 px.
  EXPECT_EQ(c->silhouette[0].outer.size(), 8u);
  EXPECT_NEAR(c->silhouette[0].Area(), 10.6 * 6.6 - 4 * 0.5 * 0.8 * 0.8, 1e-9);
  // Border cracks stay on the border.
  cv::Mat b(30, 30, CV_8U, cv::Scalar(0));
  cv::rectangle(b, cv::Rect(0, 10, 12, 8), cv::Scalar(255), cv::FILLED);
  auto d = ExtractContours(b, o);
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d->summary.border_edges, 1u);
  double minx = 1e9;
  for (const auto& p : d->silhouette[0].outer) minx = std::min(minx, p.x());
  EXPECT_EQ(minx, -0.5);
}

TEST(Contours, OffsetContourLiesLessInsideTheTrueOutline) {
  // A disc sampled at pixel centres: its true outline lies between the
  // foreground and the background centres, up to 0.5 px outside the crack
  // midpoints. A contour inside the true outline cuts truth out of every cone
  // (issue 4: every true vertex within 0.5 px of the hull).
  const double cx = 100.3, cy = 99.6, radius = 61.7;
  cv::Mat m(200, 200, CV_8U, cv::Scalar(0));
  for (int y = 0; y < m.rows; ++y) {
    for (int x = 0; x < m.cols; ++x) {
      if (std::hypot(x - cx, y - cy) < radius) m.at<uint8_t>(y, x) = 255;
    }
  }
  ContourOptions midpoints;  // the former contour: crack midpoints
  midpoints.outward_offset_px = 0;
  ContourOptions contained;  // one-sided simplification on top of the offset
  contained.contain_traced = true;
  double worst[3];
  size_t wrong[3], vertices[3];
  const ContourOptions* opts[3] = {&midpoints, nullptr, &contained};
  for (int i = 0; i < 3; ++i) {
    auto c = opts[i] ? ExtractContours(m, *opts[i]) : ExtractContours(m);
    ASSERT_TRUE(c.ok());
    ASSERT_EQ(c->silhouette.size(), 1u);
    const Ring& r = c->silhouette[0].outer;
    worst[i] = 0;  // how far the contour lies inside the true outline
    for (int k = 0; k < 3600; ++k) {
      const double a = 2 * M_PI * k / 3600;
      worst[i] = std::max(worst[i], -SignedDistance(r, {cx + radius * std::cos(a), cy + radius * std::sin(a)}));
    }
    wrong[i] = 0;  // pixel centres whose label the contour changes
    for (int y = 0; y < m.rows; ++y) {
      for (int x = 0; x < m.cols; ++x) wrong[i] += Contains(c->silhouette, Eigen::Vector2d(x, y)) != (m.at<uint8_t>(y, x) > 127);
    }
    vertices[i] = c->summary.vertices;
    std::printf("%s: %.3f px inside the truth at worst, %zu pixel centres relabelled, %zu vertices\n",
                i == 0 ? "midpoints" : i == 1 ? "default" : "contained", worst[i], wrong[i], vertices[i]);
  }
  EXPECT_LT(worst[1], worst[0] - 0.25);  // the offset moves the contour out by 0.3 px
  EXPECT_LE(worst[2], 0.2);              // one-sided: only the sampling error is left
  // Chords still cut foreground centres here and there (as they did without
  // the offset): on at most 15 % of the outline's length.
  EXPECT_LE(wrong[1], size_t(0.15 * 2 * M_PI * radius));
  EXPECT_EQ(vertices[1], vertices[0]);   // same simplification, same count
}

TEST(Contours, RejectsBadInput) {
  EXPECT_FALSE(ExtractContours(cv::Mat()).ok());
  ContourOptions opt;
  opt.simplify_tolerance_px = -1;
  EXPECT_FALSE(opt.Validate().ok());
  ContourOptions off;
  off.outward_offset_px = 0.5;  // would put the background centres on the contour
  EXPECT_FALSE(off.Validate().ok());
  cv::Mat f(4, 4, CV_32F, cv::Scalar(0));
  EXPECT_FALSE(ExtractContours(f).ok());
  cv::Mat empty(10, 10, CV_8U, cv::Scalar(0));
  auto c = ExtractContours(empty);
  ASSERT_TRUE(c.ok());
  EXPECT_TRUE(c->silhouette.empty());
  cv::Mat full(10, 10, CV_8U, cv::Scalar(255));
  auto g = ExtractContours(full);
  ASSERT_TRUE(g.ok());
  ASSERT_EQ(g->silhouette.size(), 1u);
  EXPECT_EQ(g->summary.border_edges, g->silhouette[0].outer.size());
}

}  // namespace
}  // namespace hullcast::recon
namespace hullcast::recon {
namespace {

// Pixel centres inside the (simplified) contour polygons.
cv::Mat RasterizeSilhouette(const Silhouette& s, int w, int h) {
  cv::Mat out(h, w, CV_8U, cv::Scalar(0));
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) out.at<uint8_t>(y, x) = Contains(s, Eigen::Vector2d(x, y)) ? 255 : 0;
  }
  return out;
}

TEST(Contours, OutlineBoundRasterisesBackToTheMaskAndKeepsCorners) {
  // Random blobs: with the background centres kept outside, the simplified
  // contour still separates foreground from background centres exactly.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  const ContourOptions bound = ContourOptions::OutlineBound();
  ASSERT_TRUE(bound.Validate().ok());
  size_t bound_vertices = 0, default_vertices = 0;
  for (int t = 0; t < 20; ++t) {
    cv::Mat m(80, 90, CV_8U, cv::Scalar(0));
    for (int k = 0; k < 4; ++k) {
      cv::ellipse(m, {int(20 + 50 * u(rng)), int(20 + 40 * u(rng))}, {int(4 + 15 * u(rng)), int(3 + 12 * u(rng))},
                  180 * u(rng), 0, 360, cv::Scalar(255), -1);
    }
    auto c = ExtractContours(m, bound);
    auto d = ExtractContours(m);
    ASSERT_TRUE(c.ok() && d.ok());
    bound_vertices += c->summary.vertices;
    default_vertices += d->summary.vertices;
    const cv::Mat r = RasterizeSilhouette(c->silhouette, m.cols, m.rows);
    EXPECT_EQ(cv::countNonZero(r != m), 0) << "case " << t;
  }
  EXPECT_GT(bound_vertices, default_vertices);
  // A square: its corners stay (0.18 px beyond each pixel corner, diagonally),
  // where midpoints cut them by 0.35 px.
  cv::Mat sq(20, 20, CV_8U, cv::Scalar(0));
  sq(cv::Rect(5, 5, 8, 8)).setTo(255);  // pixel centres 5..12
  auto c = ExtractContours(sq, bound);
  ASSERT_TRUE(c.ok());
  ASSERT_EQ(c->silhouette.size(), 1u);
  double best = 1e9;
  for (const auto& v : c->silhouette[0].outer) best = std::min(best, (v - Eigen::Vector2d(4.5 - 0.18, 4.5 - 0.18)).norm());
  EXPECT_LT(best, 1e-9);
  // Invalid corner options are refused.
  ContourOptions bad = bound;
  bad.corner_offset_px = 0.5;
  EXPECT_FALSE(bad.Validate().ok());
  bad = bound;
  bad.simplify_inward_px = -1;
  EXPECT_FALSE(bad.Validate().ok());
}

}  // namespace
}  // namespace hullcast::recon
