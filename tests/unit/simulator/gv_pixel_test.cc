#include "simulator/gv_pixel.h"

#include <random>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "simulator/gv_frame_source.h"

namespace hullcast::sim {
namespace {

cv::Mat RandomRgb(int w, int h, uint32_t seed) {
  cv::Mat img(h, w, CV_8UC3);
  std::mt19937 rng(seed);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) img.at<cv::Vec3b>(y, x) = cv::Vec3b(rng() & 0xff, rng() & 0xff, rng() & 0xff);
  return img;
}

TEST(GvPixel, NamesRoundTrip) {
  for (const auto& name : GvPixelFormatNames()) {
    auto f = ParseGvPixelFormat(name);
    ASSERT_TRUE(f.ok()) << name;
    EXPECT_EQ(GvPixelFormatName(*f), name);
    EXPECT_TRUE(IsGvPixelFormat(static_cast<uint32_t>(*f)));
  }
  EXPECT_FALSE(ParseGvPixelFormat("YUV422").ok());
  EXPECT_THAT(ParseGvPixelFormat("YUV422").status().message(), ::testing::HasSubstr("BayerRG8"));
  EXPECT_EQ(GvBytesPerPixel(GvPixelFormat::kRGB8), 3);
  EXPECT_EQ(GvBytesPerPixel(GvPixelFormat::kMono16), 2);
  EXPECT_EQ(GvBytesPerPixel(GvPixelFormat::kBayerGB8), 1);
}

TEST(GvPixel, Rgb8IsAnExactCopyOfTheWindow) {
  const cv::Mat rgb = RandomRgb(64, 48, 1);
  std::vector<uint8_t> out(20 * 10 * 3);
  ASSERT_TRUE(ConvertRgbToGv(rgb, GvPixelFormat::kRGB8, 5, 7, 20, 10, out.data(), out.size()).ok());
  for (int y = 0; y < 10; ++y)
    for (int x = 0; x < 20; ++x)
      for (int c = 0; c < 3; ++c) ASSERT_EQ(out[(y * 20 + x) * 3 + c], rgb.at<cv::Vec3b>(y + 7, x + 5)[c]);
}

TEST(GvPixel, Mono8IsLumaAndMono16Scales) {
  const cv::Mat rgb = RandomRgb(32, 16, 2);
  cv::Mat grey;
  cv::cvtColor(rgb, grey, cv::COLOR_RGB2GRAY);
  std::vector<uint8_t> out(32 * 16);
  ASSERT_TRUE(ConvertRgbToGv(rgb, GvPixelFormat::kMono8, 0, 0, 32, 16, out.data(), out.size()).ok());
  EXPECT_EQ(cv::norm(grey, cv::Mat(16, 32, CV_8UC1, out.data()), cv::NORM_INF), 0.0);
  std::vector<uint8_t> out16(32 * 16 * 2);
  ASSERT_TRUE(ConvertRgbToGv(rgb, GvPixelFormat::kMono16, 0, 0, 32, 16, out16.data(), out16.size()).ok());
  const auto* p = reinterpret_cast<const uint16_t*>(out16.data());
  for (int i = 0; i < 32 * 16; ++i) ASSERT_EQ(p[i], grey.data[i] * 257);
}

// Each photosite records the channel its filter passes: PFNC names list the
// top-left 2×2 cell row by row.
TEST(GvPixel, BayerMosaicTakesTheFilteredChannel) {
  const cv::Mat rgb = RandomRgb(9, 6, 3);  // odd width covers the last column
  struct Case { GvPixelFormat f; int c[4]; };
  const Case cases[] = {{GvPixelFormat::kBayerRG8, {0, 1, 1, 2}},
                        {GvPixelFormat::kBayerBG8, {2, 1, 1, 0}},
                        {GvPixelFormat::kBayerGR8, {1, 0, 2, 1}},
                        {GvPixelFormat::kBayerGB8, {1, 2, 0, 1}}};
  for (const auto& k : cases) {
    std::vector<uint8_t> out(9 * 6);
    ASSERT_TRUE(ConvertRgbToGv(rgb, k.f, 0, 0, 9, 6, out.data(), out.size()).ok());
    for (int y = 0; y < 6; ++y)
      for (int x = 0; x < 9; ++x)
        ASSERT_EQ(out[y * 9 + x], rgb.at<cv::Vec3b>(y, x)[k.c[(y & 1) * 2 + (x & 1)]])
            << GvPixelFormatName(k.f) << " at " << x << "," << y;
  }
}

// The decode path maps PFNC Bayer names onto OpenCV's (differently named)
// demosaicing codes: a flat colour must come back as itself for every pattern.
TEST(GvPixel, BayerRoundTripKeepsFlatColours) {
  cv::Mat rgb(16, 16, CV_8UC3, cv::Scalar(200, 90, 30));
  for (auto f : {GvPixelFormat::kBayerRG8, GvPixelFormat::kBayerBG8, GvPixelFormat::kBayerGR8,
                 GvPixelFormat::kBayerGB8}) {
    std::vector<uint8_t> raw(16 * 16);
    ASSERT_TRUE(ConvertRgbToGv(rgb, f, 0, 0, 16, 16, raw.data(), raw.size()).ok());
    auto back = GvToRgb(raw.data(), raw.size(), f, 16, 16);
    ASSERT_TRUE(back.ok());
    const cv::Vec3b centre = back->at<cv::Vec3b>(8, 8);
    EXPECT_NEAR(centre[0], 200, 1) << GvPixelFormatName(f);
    EXPECT_NEAR(centre[1], 90, 1) << GvPixelFormatName(f);
    EXPECT_NEAR(centre[2], 30, 1) << GvPixelFormatName(f);
  }
}

TEST(GvPixel, RegionOutsideTheRenderResizesTheWholeView) {
  cv::Mat rgb(10, 20, CV_8UC3, cv::Scalar(10, 20, 30));
  std::vector<uint8_t> out(40 * 20 * 3);
  ASSERT_TRUE(ConvertRgbToGv(rgb, GvPixelFormat::kRGB8, 0, 0, 40, 20, out.data(), out.size()).ok());
  EXPECT_EQ(out[0], 10);
  EXPECT_EQ(out[out.size() - 1], 30);
}

TEST(GvPixel, RejectsSmallBuffersAndBadInput) {
  cv::Mat rgb(10, 10, CV_8UC3, cv::Scalar::all(0));
  std::vector<uint8_t> out(10 * 10 * 3 - 1);
  EXPECT_EQ(ConvertRgbToGv(rgb, GvPixelFormat::kRGB8, 0, 0, 10, 10, out.data(), out.size()).code(),
            StatusCode::kInvalidArgument);
  cv::Mat grey(10, 10, CV_8UC1);
  EXPECT_FALSE(ConvertRgbToGv(grey, GvPixelFormat::kMono8, 0, 0, 10, 10, out.data(), out.size()).ok());
  EXPECT_FALSE(GvToRgb(out.data(), 5, GvPixelFormat::kMono8, 10, 10).ok());
}

TEST(PatternFrameSource, CodeSurvivesEveryPixelFormat) {
  PatternFrameSource source(8, 320, 240);
  for (int64_t frame : {0, 1, 77, 65535, 1234567}) {
    for (int camera : {0, 5, 7}) {
      cv::Mat rgb;
      ASSERT_TRUE(source.RenderRgb(frame, camera, &rgb).ok());
      for (const auto& name : GvPixelFormatNames()) {
        const GvPixelFormat f = *ParseGvPixelFormat(name);
        std::vector<uint8_t> raw(320 * 240 * GvBytesPerPixel(f));
        ASSERT_TRUE(ConvertRgbToGv(rgb, f, 0, 0, 320, 240, raw.data(), raw.size()).ok());
        auto back = GvToRgb(raw.data(), raw.size(), f, 320, 240);
        ASSERT_TRUE(back.ok());
        auto code = DecodePatternFrame(*back);
        ASSERT_TRUE(code.ok()) << name << ": " << code.status().ToString();
        EXPECT_EQ(code->frame, frame) << name;
        EXPECT_EQ(code->camera, camera) << name;
      }
    }
  }
}

TEST(PatternFrameSource, ForeignImagesHaveNoCode) {
  cv::Mat flat(240, 320, CV_8UC3, cv::Scalar::all(128));
  EXPECT_FALSE(DecodePatternFrame(flat).ok());
  EXPECT_FALSE(DecodePatternFrame(RandomRgb(320, 240, 9)).ok());
}

}  // namespace
}  // namespace hullcast::sim
