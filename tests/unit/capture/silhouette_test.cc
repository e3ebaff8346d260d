#include "capture/silhouette.h"

#include <random>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "capture/bitmask.h"
#include "tests/unit/capture/synthetic_scene.h"

namespace hullcast::capture {
namespace {

using testing::IoU;

SilhouetteOptions NoCleanup(double tolerance) {
  SilhouetteOptions o;
  o.cleanup.open_radius = 0;
  o.cleanup.close_radius = 0;
  o.cleanup.min_component_area = 0;
  o.cleanup.max_hole_area = 0;
  o.simplify_tolerance_px = tolerance;
  return o;
}

// Rasterises the silhouette with cv::fillPoly (even–odd over outer and holes, via
// XOR of per-ring fills). fillPoly counts pixels on an edge as inside, so it draws
// on a 4× finer grid (where the polygon's edges fall between sub-pixel centres)
// and the result is area-averaged back: a pixel is set when most of it is inside.
cv::Mat Rasterise(const Silhouette& s, cv::Size size) {
  constexpr int kShift = 8, kUp = 4;
  const cv::Size big(size.width * kUp, size.height * kUp);
  cv::Mat fine = cv::Mat::zeros(big, CV_8UC1);
  auto ring_mask = [&](const Ring& r) {
    std::vector<cv::Point> pts;
    // Pixel x spans [x − 0.5, x + 0.5] = sub-pixels kUp·x .. kUp·x + kUp − 1.
    for (const auto& v : r)
      pts.emplace_back(cvRound(((v.x() + 0.5) * kUp - 0.5) * (1 << kShift)),
                       cvRound(((v.y() + 0.5) * kUp - 0.5) * (1 << kShift)));
    cv::Mat m = cv::Mat::zeros(big, CV_8UC1);
    cv::fillPoly(m, std::vector<std::vector<cv::Point>>{pts}, 255, cv::LINE_8, kShift);
    return m;
  };
  for (const auto& poly : s) {
    cv::Mat m = ring_mask(poly.outer);
    for (const auto& h : poly.holes) cv::bitwise_xor(m, ring_mask(h), m);
    cv::bitwise_or(fine, m, fine);
  }
  cv::Mat out;
  cv::resize(fine, out, size, 0, 0, cv::INTER_AREA);
  return out > 127;
}

// Exact: pixel centres inside the polygons are exactly the mask's pixels.
cv::Mat ByContains(const Silhouette& s, cv::Size size) {
  cv::Mat out = cv::Mat::zeros(size, CV_8UC1);
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x)
      if (Contains(s, Eigen::Vector2d(x, y))) out.at<uint8_t>(y, x) = 255;
  return out;
}

cv::Mat RandomShapes(std::mt19937& rng, cv::Size size) {
  cv::Mat m = cv::Mat::zeros(size, CV_8UC1);
  std::uniform_int_distribution<int> X(-20, size.width + 20), Y(-20, size.height + 20), R(3, 60);
  std::uniform_real_distribution<double> A(0, 180);
  for (int i = 0; i < 8; ++i) cv::ellipse(m, {X(rng), Y(rng)}, {R(rng), R(rng)}, A(rng), 0, 360, 255, -1);
  for (int i = 0; i < 6; ++i) cv::ellipse(m, {X(rng), Y(rng)}, {R(rng) / 2, R(rng) / 2}, A(rng), 0, 360, 0, -1);
  for (int i = 0; i < 4; ++i) cv::ellipse(m, {X(rng), Y(rng)}, {R(rng) / 4 + 1, R(rng) / 4 + 1}, 0, 0, 360, 255, -1);
  // Salt: isolated pixels and diagonal pairs (saddles).
  std::uniform_int_distribution<int> px(0, size.width - 2), py(0, size.height - 2);
  for (int i = 0; i < 40; ++i) {
    const int x = px(rng), y = py(rng);
    m.at<uint8_t>(y, x) = 255;
    if (i % 2) m.at<uint8_t>(y + 1, x + 1) = 255;
  }
  return m;
}

TEST(SilhouetteTest, CrackContoursAreExactAndOriented) {
  std::mt19937 rng(5);
  for (int trial = 0; trial < 12; ++trial) {
    const cv::Size size(120 + 13 * trial, 90 + 7 * trial);
    const cv::Mat m = RandomShapes(rng, size);
    SilhouetteExtractor ex(NoCleanup(0.0));
    SilhouetteResult res;
    cv::Mat out;
    ASSERT_TRUE(ex.ProcessMask(m, &out, &res).ok());
    EXPECT_EQ(cv::countNonZero(out != m), 0);
    double area = 0;
    for (const auto& poly : res.silhouette) {
      EXPECT_GT(SignedArea(poly.outer), 0);
      for (const auto& h : poly.holes) EXPECT_LT(SignedArea(h), 0);
      area += poly.Area();
    }
    // Crack boundaries enclose exactly the mask's pixels.
    EXPECT_DOUBLE_EQ(area, cv::countNonZero(m)) << "trial " << trial;
    EXPECT_EQ(cv::countNonZero(ByContains(res.silhouette, size) != m), 0) << "trial " << trial;
    // The same number of objects as OpenCV's 8-connected labelling.
    cv::Mat labels;
    EXPECT_EQ(static_cast<int>(res.silhouette.size()), cv::connectedComponents(m, labels, 8) - 1);
  }
}

TEST(SilhouetteTest, SimplifiedContoursReprojectOntoTheMask) {
  std::mt19937 rng(9);
  for (int trial = 0; trial < 6; ++trial) {
    const cv::Size size(320, 240);
    cv::Mat m = cv::Mat::zeros(size, CV_8UC1);
    cv::ellipse(m, {160, 120}, {110 - 2 * trial, 80 + trial}, 3.0 * trial, 0, 360, 255, -1);
    cv::ellipse(m, {140, 110}, {30, 20}, 30, 0, 360, 0, -1);        // a hole
    cv::circle(m, {230, 130}, 15, 0, -1);                            // another
    cv::circle(m, {230, 130}, 6, 255, -1);                           // an island in it
    cv::circle(m, {300 - trial, 20}, 25, 255, -1);                   // cut by the border
    SilhouetteOptions o;
    o.simplify_tolerance_px = 1.0;
    o.cleanup.min_component_area = 50;
    o.cleanup.max_hole_area = 50;
    SilhouetteExtractor ex(o);
    SilhouetteResult res;
    ASSERT_TRUE(ex.ProcessMask(m, nullptr, &res).ok());
    ASSERT_EQ(res.silhouette.size(), 3u);
    EXPECT_EQ(res.summary.holes, 2);
    for (const auto& poly : res.silhouette) {
      EXPECT_TRUE(IsPositivelyOriented(poly.outer));
      for (const auto& h : poly.holes) EXPECT_FALSE(IsPositivelyOriented(h));
    }
    EXPECT_GE(IoU(Rasterise(res.silhouette, size), m), 0.99);
    EXPECT_LT(res.summary.vertices, res.summary.boundary_corners / 3);
  }
}

TEST(SilhouetteTest, SmallBlobsRemovedAndSmallHolesFilled) {
  cv::Mat m = cv::Mat::zeros(200, 300, CV_8UC1);
  cv::rectangle(m, cv::Rect(50, 40, 150, 120), 255, -1);
  cv::rectangle(m, cv::Rect(70, 60, 5, 5), 0, -1);       // 25-pixel hole: filled
  cv::rectangle(m, cv::Rect(120, 80, 40, 40), 0, -1);    // 1600-pixel hole: kept
  cv::rectangle(m, cv::Rect(250, 20, 6, 6), 255, -1);    // 36-pixel blob: removed
  cv::rectangle(m, cv::Rect(230, 150, 40, 30), 255, -1); // 1200-pixel blob: kept
  m.at<uint8_t>(5, 5) = 255;                             // speckle
  SilhouetteOptions o;
  o.cleanup.min_component_area = 100;
  o.cleanup.max_hole_area = 100;
  o.cleanup.open_radius = 0;
  o.cleanup.close_radius = 0;
  SilhouetteExtractor ex(o);
  SilhouetteResult res;
  cv::Mat out;
  ASSERT_TRUE(ex.ProcessMask(m, &out, &res).ok());
  EXPECT_EQ(res.summary.cleanup.components_removed, 2);
  EXPECT_EQ(res.summary.cleanup.pixels_removed, 37);
  EXPECT_EQ(res.summary.cleanup.holes_filled, 1);
  EXPECT_EQ(res.summary.cleanup.pixels_filled, 25);
  ASSERT_EQ(res.silhouette.size(), 2u);
  EXPECT_EQ(res.silhouette[0].holes.size(), 1u);
  EXPECT_EQ(out.at<uint8_t>(62, 72), 255);
  EXPECT_EQ(out.at<uint8_t>(100, 140), 0);
  EXPECT_EQ(out.at<uint8_t>(22, 252), 0);
  EXPECT_EQ(out.at<uint8_t>(160, 240), 255);
  EXPECT_EQ(cv::countNonZero(out), 150 * 120 - 1600 + 1200);
  // Rectangles simplify to their four corners.
  EXPECT_EQ(res.silhouette[0].outer.size(), 4u);
  EXPECT_EQ(res.silhouette[0].holes[0].size(), 4u);
  // Corners sit on pixel boundaries: the rectangle's top-left pixel (50, 40) has its corner at (49.5, 39.5).
  ASSERT_TRUE(ex.SetOptions([&] { auto e = o; e.simplify_tolerance_px = 0; return e; }()).ok());
  ASSERT_TRUE(ex.ProcessMask(m, &out, &res).ok());
  EXPECT_EQ(res.silhouette[0].outer.size(), 4u);
  bool found = false;
  for (const auto& v : res.silhouette[0].outer) found |= v.x() == 49.5 && v.y() == 39.5;
  EXPECT_TRUE(found);
}

TEST(SilhouetteTest, DiagonalPixelsAreOneObject) {
  cv::Mat m = cv::Mat::zeros(10, 10, CV_8UC1);
  m.at<uint8_t>(3, 3) = m.at<uint8_t>(4, 4) = m.at<uint8_t>(5, 5) = 255;
  SilhouetteExtractor ex(NoCleanup(0.0));
  SilhouetteResult res;
  ASSERT_TRUE(ex.ProcessMask(m, nullptr, &res).ok());
  ASSERT_EQ(res.silhouette.size(), 1u);
  EXPECT_DOUBLE_EQ(res.silhouette[0].Area(), 3.0);
  EXPECT_EQ(res.silhouette[0].outer.size(), 12u);
  // A diagonal ring of background pixels does not make a hole out of 4-connected bits.
  cv::Mat r = cv::Mat::zeros(7, 7, CV_8UC1);
  cv::rectangle(r, cv::Rect(1, 1, 5, 5), 255, -1);
  r.at<uint8_t>(3, 3) = 0;
  ASSERT_TRUE(ex.ProcessMask(r, nullptr, &res).ok());
  ASSERT_EQ(res.silhouette.size(), 1u);
  ASSERT_EQ(res.silhouette[0].holes.size(), 1u);
  EXPECT_DOUBLE_EQ(SignedArea(res.silhouette[0].holes[0]), -1.0);
}

TEST(SilhouetteTest, OpeningRemovesSpeckleAndSpurs) {
  cv::Mat m = cv::Mat::zeros(100, 100, CV_8UC1);
  cv::circle(m, {50, 50}, 30, 255, -1);
  cv::line(m, {80, 50}, {98, 50}, 255, 1);  // one-pixel spur
  m.at<uint8_t>(5, 5) = 255;
  SilhouetteOptions o = NoCleanup(0.0);
  o.cleanup.open_radius = 1;
  SilhouetteExtractor ex(o);
  SilhouetteResult res;
  cv::Mat out;
  ASSERT_TRUE(ex.ProcessMask(m, &out, &res).ok());
  EXPECT_EQ(res.silhouette.size(), 1u);
  EXPECT_EQ(out.at<uint8_t>(50, 95), 0);
  EXPECT_EQ(out.at<uint8_t>(5, 5), 0);
  EXPECT_EQ(out.at<uint8_t>(50, 50), 255);
}

TEST(SilhouetteTest, BadInputIsAnError) {
  SilhouetteExtractor ex;
  SilhouetteResult res;
  EXPECT_EQ(ex.ProcessMask(cv::Mat(), nullptr, &res).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(ex.ProcessMask(cv::Mat::zeros(10, 10, CV_8UC3), nullptr, &res).code(), StatusCode::kInvalidArgument);
  SilhouetteOptions bad;
  bad.simplify_tolerance_px = -1;
  EXPECT_FALSE(ex.SetOptions(bad).ok());
  bad = {};
  bad.cleanup.open_radius = 99;
  EXPECT_FALSE(bad.Validate().ok());
  // An empty mask is fine: no polygons.
  ASSERT_TRUE(ex.ProcessMask(cv::Mat::zeros(10, 10, CV_8UC1), nullptr, &res).ok());
  EXPECT_TRUE(res.silhouette.empty());
  // A full mask is one polygon: the image rectangle.
  ASSERT_TRUE(ex.SetOptions(NoCleanup(0.0)).ok());
  ASSERT_TRUE(ex.ProcessMask(cv::Mat(10, 12, CV_8UC1, cv::Scalar(255)), nullptr, &res).ok());
  ASSERT_EQ(res.silhouette.size(), 1u);
  EXPECT_DOUBLE_EQ(res.silhouette[0].Area(), 120.0);
}

TEST(SilhouetteTest, SimplifyKeepsARing) {
  std::vector<int32_t> square = {0, 0, 1, 0, 1, 1, 0, 1};
  std::vector<int32_t> keep;
  SimplifyClosedRing(square, 5.0, &keep);
  EXPECT_GE(keep.size(), 3u);
  SimplifyClosedRing(square, 0.0, &keep);
  EXPECT_EQ(keep.size(), 4u);
}

// --- bit masks and runs ---

TEST(BitmaskTest, RunsAndBitsRoundTrip) {
  std::mt19937 rng(3);
  for (int w : {1, 63, 64, 65, 130, 257}) {
    cv::Mat m(17, w, CV_8UC1);
    cv::randu(m, 0, 2);
    m *= 255;
    BitMask bits;
    MatToBits(m, &bits);
    EXPECT_EQ(bits.CountOnes(), cv::countNonZero(m));
    RunMask runs;
    BitsToRuns(bits, &runs);
    EXPECT_EQ(runs.Area(), cv::countNonZero(m));
    cv::Mat back;
    RunsToMat(runs, &back);
    EXPECT_EQ(cv::countNonZero(back != m), 0) << w;
    BitMask again;
    RunsToBits(runs, &again);
    EXPECT_EQ(again.words, bits.words);
    RunMask comp, merged;
    ComplementRuns(runs, &comp);
    EXPECT_EQ(comp.Area() + runs.Area(), static_cast<int64_t>(m.total()));
    MergeRuns(runs, comp, &merged);
    EXPECT_EQ(merged.runs.size(), static_cast<size_t>(m.rows));
  }
}

TEST(BitmaskTest, MorphologyMatchesOpenCV) {
  for (int w : {50, 64, 100, 200}) {
    cv::Mat m(40, w, CV_8UC1);
    cv::randu(m, 0, 4);
    m = (m > 0);
    for (int r : {1, 2}) {
      const cv::Mat k = cv::getStructuringElement(cv::MORPH_RECT, {2 * r + 1, 2 * r + 1});
      BitMask bits, scratch;
      cv::Mat expect, got;
      MatToBits(m, &bits);
      Erode(&bits, r, &scratch);
      cv::erode(m, expect, k);
      RunMask runs;
      BitsToRuns(bits, &runs);
      RunsToMat(runs, &got);
      EXPECT_EQ(cv::countNonZero(got != expect), 0) << "erode w=" << w << " r=" << r;
      MatToBits(m, &bits);
      Dilate(&bits, r, &scratch);
      cv::dilate(m, expect, k);
      BitsToRuns(bits, &runs);
      RunsToMat(runs, &got);
      EXPECT_EQ(cv::countNonZero(got != expect), 0) << "dilate w=" << w << " r=" << r;
    }
  }
}

TEST(BitmaskTest, LabelsMatchOpenCV) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 5; ++trial) {
    cv::Mat m(60, 90, CV_8UC1);
    cv::randu(m, 0, 3);
    m = (m == 0);
    BitMask bits;
    MatToBits(m, &bits);
    RunMask runs;
    BitsToRuns(bits, &runs);
    RunLabels labels;
    std::vector<int32_t> parent;
    cv::Mat cv_labels;
    LabelRuns(runs, Connectivity::kEight, &labels, &parent);
    EXPECT_EQ(labels.count, cv::connectedComponents(m, cv_labels, 8) - 1);
    LabelRuns(runs, Connectivity::kFour, &labels, &parent);
    EXPECT_EQ(labels.count, cv::connectedComponents(m, cv_labels, 4) - 1);
    int64_t total = 0;
    for (auto a : labels.area) total += a;
    EXPECT_EQ(total, cv::countNonZero(m));
  }
}

// The whole pipeline on the synthetic studio frame: its contours reproject onto the
// cleaned mask.
TEST(SilhouetteTest, SyntheticSceneEndToEnd) {
  testing::SceneParams p;
  p.person = false;
  std::vector<cv::Mat> frames;
  std::vector<ImageView> views;
  for (int i = 0; i < 8; ++i) {
    p.seed = 300 + i;
    cv::Mat rgb, t;
    testing::RenderScene(p, &rgb, &t);
    frames.push_back(rgb);
  }
  for (auto& f : frames) views.push_back({f.data, f.cols, f.rows, 3, f.step[0]});
  auto model = BackgroundModel::Learn(views, {});
  ASSERT_TRUE(model.ok());
  p.person = true;
  p.seed = 1;
  cv::Mat rgb, truth, mask;
  testing::RenderScene(p, &rgb, &truth);
  SilhouetteExtractor ex;
  SilhouetteResult res;
  ASSERT_TRUE(ex.Process(*model, {rgb.data, rgb.cols, rgb.rows, 3, rgb.step[0]}, &mask, &res).ok());
  ASSERT_EQ(res.silhouette.size(), 1u);
  EXPECT_EQ(res.silhouette[0].holes.size(), 1u);  // the arm loop
  EXPECT_GE(IoU(mask, truth), 0.97);
  EXPECT_GE(IoU(Rasterise(res.silhouette, rgb.size()), mask), 0.99);
  EXPECT_GT(res.summary.subtract_ms, 0);
}

}  // namespace
}  // namespace hullcast::capture
