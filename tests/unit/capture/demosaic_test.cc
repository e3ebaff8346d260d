#include "capture/demosaic.h"

#include <gtest/gtest.h>

namespace hullcast::capture {
namespace {

// Mosaics an RGB image by the GenICam definition of the pattern (colours of the
// top-left 2×2 block, row by row).
cv::Mat Mosaic(const cv::Mat& rgb, const char* pattern) {
  auto channel = [](char c) { return c == 'R' ? 0 : c == 'G' ? 1 : 2; };
  cv::Mat raw(rgb.size(), CV_8UC1);
  for (int y = 0; y < rgb.rows; ++y)
    for (int x = 0; x < rgb.cols; ++x)
      raw.at<uint8_t>(y, x) = rgb.at<cv::Vec3b>(y, x)[channel(pattern[(y % 2) * 2 + (x % 2)])];
  return raw;
}

TEST(DemosaicTest, EveryPatternRecoversTheColours) {
  // Smooth colour field: bilinear demosaicing is near exact on it.
  cv::Mat rgb(64, 80, CV_8UC3);
  for (int y = 0; y < rgb.rows; ++y)
    for (int x = 0; x < rgb.cols; ++x) rgb.at<cv::Vec3b>(y, x) = cv::Vec3b(200 - x, 60 + y, 30 + x / 2 + y / 2);
  const std::pair<const char*, const char*> formats[] = {
      {"BayerRG8", "RGGB"}, {"BayerGR8", "GRBG"}, {"BayerGB8", "GBRG"}, {"BayerBG8", "BGGR"}};
  for (const auto& [format, pattern] : formats) {
    auto p = BayerPatternFromPixelFormat(format);
    ASSERT_TRUE(p.ok());
    const cv::Mat raw = Mosaic(rgb, pattern);
    for (DemosaicMethod m : {DemosaicMethod::kBilinear, DemosaicMethod::kEdgeAware}) {
      cv::Mat out;
      ASSERT_TRUE(Demosaic({raw.data, raw.cols, raw.rows, 1, raw.step[0]}, *p, m, &out).ok());
      ASSERT_EQ(out.type(), CV_8UC3);
      const cv::Rect inner(4, 4, rgb.cols - 8, rgb.rows - 8);
      EXPECT_LE(cv::norm(out(inner), rgb(inner), cv::NORM_INF), 3) << format;
    }
  }
}

TEST(DemosaicTest, BadInput) {
  EXPECT_FALSE(BayerPatternFromPixelFormat("Mono8").ok());
  EXPECT_FALSE(BayerPatternFromPixelFormat("BayerRG12").ok());
  cv::Mat out;
  EXPECT_FALSE(Demosaic(ImageView{}, BayerPattern::kRGGB, DemosaicMethod::kBilinear, &out).ok());
  cv::Mat rgb(8, 8, CV_8UC3);
  EXPECT_FALSE(Demosaic({rgb.data, 8, 8, 3, rgb.step[0]}, BayerPattern::kRGGB, DemosaicMethod::kBilinear, &out).ok());
}

}  // namespace
}  // namespace hullcast::capture
