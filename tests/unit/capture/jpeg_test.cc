#include "capture/jpeg.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace hullcast::capture {
namespace {

ImageView View(const cv::Mat& m) { return {m.data, m.cols, m.rows, m.channels(), m.step[0]}; }

TEST(JpegTest, EncodesRgbInRgbOrder) {
  cv::Mat rgb(120, 160, CV_8UC3, cv::Scalar(220, 30, 40));  // red, in R G B order
  cv::circle(rgb, {80, 60}, 30, cv::Scalar(20, 200, 60), -1);
  const cv::Mat original = rgb.clone();
  JpegImage jpg;
  ASSERT_TRUE(EncodeJpeg(View(rgb), {}, &jpg).ok());
  EXPECT_EQ(cv::norm(rgb, original, cv::NORM_INF), 0.0);  // the input is not touched
  EXPECT_EQ(jpg.width, 160);
  EXPECT_EQ(jpg.height, 120);
  const cv::Mat bgr = cv::imdecode(jpg.bytes, cv::IMREAD_COLOR);
  ASSERT_FALSE(bgr.empty());
  cv::Mat back;
  cv::cvtColor(bgr, back, cv::COLOR_BGR2RGB);
  EXPECT_GT(cv::PSNR(back, rgb), 30.0);
  const cv::Vec3b corner = back.at<cv::Vec3b>(5, 5);
  EXPECT_GT(corner[0], 180);
  EXPECT_LT(corner[2], 90);
}

TEST(JpegTest, QualityAndDownscale) {
  cv::Mat rgb(240, 320, CV_8UC3);
  cv::randu(rgb, 0, 255);
  cv::GaussianBlur(rgb, rgb, {5, 5}, 2);
  JpegImage hi, lo, small;
  ASSERT_TRUE(EncodeJpeg(View(rgb), {95, 1}, &hi).ok());
  ASSERT_TRUE(EncodeJpeg(View(rgb), {30, 1}, &lo).ok());
  ASSERT_TRUE(EncodeJpeg(View(rgb), {85, 4}, &small).ok());
  EXPECT_LT(lo.bytes.size(), hi.bytes.size());
  EXPECT_EQ(small.width, 80);
  EXPECT_EQ(small.height, 60);
  EXPECT_EQ(cv::imdecode(small.bytes, cv::IMREAD_UNCHANGED).cols, 80);
  cv::Mat grey(50, 60, CV_8UC1, cv::Scalar(128));
  JpegImage g;
  ASSERT_TRUE(EncodeJpeg(View(grey), {}, &g).ok());
  EXPECT_EQ(cv::imdecode(g.bytes, cv::IMREAD_UNCHANGED).channels(), 1);
}

TEST(JpegTest, BadInput) {
  JpegImage out;
  EXPECT_FALSE(EncodeJpeg(ImageView{}, {}, &out).ok());
  cv::Mat rgba(10, 10, CV_8UC4);
  EXPECT_FALSE(EncodeJpeg(View(rgba), {}, &out).ok());
  cv::Mat rgb(10, 10, CV_8UC3, cv::Scalar::all(0));
  EXPECT_FALSE(EncodeJpeg(View(rgb), {0, 1}, &out).ok());
  EXPECT_FALSE(EncodeJpeg(View(rgb), {85, 0}, &out).ok());
  EXPECT_FALSE(EncodeJpeg(View(rgb), {85, 20}, &out).ok());
}

}  // namespace
}  // namespace hullcast::capture
