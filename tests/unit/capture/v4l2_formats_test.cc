// V4L2 pure parts (acceptance 4): YUYV → RGB, MJPEG decoding, timestamps,
// sequence gap counting, format choice; and a real /dev/video* device when the
// machine has one.
#include <gtest/gtest.h>

#include <linux/videodev2.h>

#include <filesystem>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "capture/frame_convert.h"
#include "capture/v4l2_camera.h"

namespace hullcast::capture {
namespace {

TEST(YuyvToRgb, Bt601LimitedRangeReferenceColours) {
  // Y U Y V for white, black, and the primaries at 75 % (BT.601 colour bars).
  struct C { uint8_t y, u, v; int r, g, b; };
  const C colours[] = {{235, 128, 128, 255, 255, 255}, {16, 128, 128, 0, 0, 0},
                       {65, 100, 212, 191, 0, 0},      {112, 72, 58, 0, 191, 0},
                       {35, 212, 114, 0, 0, 191}};
  for (const C& c : colours) {
    const uint8_t yuyv[4] = {c.y, c.u, c.y, c.v};
    cv::Mat rgb;
    ASSERT_TRUE(YuyvToRgb(yuyv, 4, 2, 1, 4, &rgb).ok());
    for (int x = 0; x < 2; ++x) {
      const cv::Vec3b p = rgb.at<cv::Vec3b>(0, x);
      EXPECT_NEAR(p[0], c.r, 3) << int(c.y);
      EXPECT_NEAR(p[1], c.g, 3) << int(c.y);
      EXPECT_NEAR(p[2], c.b, 3) << int(c.y);
    }
  }
}

TEST(YuyvToRgb, MatchesOpenCvOnRandomImage) {
  cv::Mat yuyv(48, 64, CV_8UC2);
  cv::randu(yuyv, 16, 235);
  cv::Mat ours, ref;
  ASSERT_TRUE(YuyvToRgb(yuyv.data, yuyv.total() * 2, 64, 48, yuyv.step, &ours).ok());
  cv::cvtColor(yuyv, ref, cv::COLOR_YUV2RGB_YUYV);
  cv::Mat diff;
  cv::absdiff(ours, ref, diff);
  double maxv = 0;
  cv::minMaxLoc(diff.reshape(1), nullptr, &maxv);
  EXPECT_LE(maxv, 3.0);
}

TEST(YuyvToRgb, RejectsBadInput) {
  const uint8_t d[8] = {};
  cv::Mat rgb;
  EXPECT_FALSE(YuyvToRgb(d, 8, 3, 1, 8, &rgb).ok());   // odd width
  EXPECT_TRUE(YuyvToRgb(d, 8, 2, 2, 4, &rgb).ok());    // exactly two rows of 4 bytes
  EXPECT_FALSE(YuyvToRgb(d, 7, 2, 2, 4, &rgb).ok());   // truncated
  EXPECT_FALSE(YuyvToRgb(d, 8, 0, 1, 4, &rgb).ok());   // zero size
}

TEST(FrameToImage, MjpegDecodesAndCorruptIsDataLoss) {
  cv::Mat bgr(40, 60, CV_8UC3, cv::Scalar(10, 200, 30));
  std::vector<uint8_t> jpg;
  ASSERT_TRUE(cv::imencode(".jpg", bgr, jpg));
  CameraFrame f;
  f.pixel_format = "MJPEG";
  f.width = 60;
  f.height = 40;
  f.data = jpg;
  cv::Mat rgb;
  ASSERT_TRUE(FrameToImage(f, &rgb).ok());
  EXPECT_NEAR(rgb.at<cv::Vec3b>(20, 30)[0], 30, 4);  // R
  EXPECT_NEAR(rgb.at<cv::Vec3b>(20, 30)[1], 200, 4);
  f.data.assign(jpg.begin(), jpg.begin() + 20);  // truncated header
  EXPECT_EQ(FrameToImage(f, &rgb).code(), StatusCode::kDataLoss);
  f.data.assign(100, 0xAB);
  EXPECT_EQ(FrameToImage(f, &rgb).code(), StatusCode::kDataLoss);
}

TEST(FrameToImage, UnknownFormatShortBufferAndZeroSize) {
  CameraFrame f;
  f.pixel_format = "Mono16";
  f.width = 4;
  f.height = 4;
  f.data.assign(32, 0);
  cv::Mat m;
  EXPECT_EQ(FrameToImage(f, &m).code(), StatusCode::kInvalidArgument);
  f.pixel_format = "RGB8";
  f.data.assign(47, 0);
  EXPECT_EQ(FrameToImage(f, &m).code(), StatusCode::kDataLoss);
  f.data.assign(48, 7);
  ASSERT_TRUE(FrameToImage(f, &m).ok());
  EXPECT_EQ(m.type(), CV_8UC3);
  f.width = 0;
  EXPECT_EQ(FrameToImage(f, &m).code(), StatusCode::kInvalidArgument);
}

TEST(V4l2Timestamps, TimevalAndMonotonicToWall) {
  timeval tv{12, 345678};
  EXPECT_EQ(TimevalToNanos(tv), 12'345'678'000LL);
  // A frame stamped 5 ms before the simultaneous reading.
  EXPECT_EQ(MonotonicToWall(1'000'000'000, 1'005'000'000, 1'700'000'000'000'000'000LL),
            1'700'000'000'000'000'000LL - 5'000'000);
}

TEST(SequenceGapCounter, CountsMissingFramesAndWraps) {
  SequenceGapCounter g;
  EXPECT_EQ(g.Next(10), 0u);
  EXPECT_EQ(g.Next(11), 0u);
  EXPECT_EQ(g.Next(14), 2u);
  EXPECT_EQ(g.Next(0xFFFFFFFFu), 0u);  // backwards: a restart, not 4e9 drops
  EXPECT_EQ(g.Next(1), 1u);            // wrapped past 0
  EXPECT_EQ(g.gaps(), 3u);
  g.Reset();
  EXPECT_EQ(g.Next(100), 0u);
}

TEST(V4l2Formats, FourccAndChoice) {
  EXPECT_EQ(FourccName(V4L2_PIX_FMT_YUYV), "YUYV");
  EXPECT_EQ(FourccName(V4L2_PIX_FMT_MJPEG), "MJPEG");
  EXPECT_EQ(ChooseFormat({V4L2_PIX_FMT_MJPEG, V4L2_PIX_FMT_YUYV}, "MJPEG"), std::optional<uint32_t>(V4L2_PIX_FMT_MJPEG));
  EXPECT_EQ(ChooseFormat({V4L2_PIX_FMT_MJPEG, V4L2_PIX_FMT_YUYV}, "RGB8"), std::optional<uint32_t>(V4L2_PIX_FMT_YUYV));
  EXPECT_EQ(ChooseFormat({V4L2_PIX_FMT_MJPEG}, "RGB8"), std::optional<uint32_t>(V4L2_PIX_FMT_MJPEG));
  EXPECT_FALSE(ChooseFormat({V4L2_PIX_FMT_NV12}, "RGB8").has_value());
}

// Needs a UVC camera: CI machines and containers have none, so it skips there.
TEST(V4l2Device, GrabsFramesFromARealCamera) {
  const auto devices = ListV4l2Cameras();
  if (devices.empty()) {
    GTEST_SKIP() << "no V4L2 capture device (/dev/video*) on this machine: the real-device test needs a UVC camera";
  }
  V4l2Camera cam(devices.front().id);
  ASSERT_TRUE(cam.Open().ok()) << cam.last_error();
  CameraSettings s;
  s.width = 640;
  s.height = 480;
  s.trigger = TriggerMode::kFreeRun;
  ASSERT_TRUE(cam.Configure(s).ok()) << cam.last_error();
  ASSERT_TRUE(cam.Start().ok()) << cam.last_error();
  int ok = 0;
  int64_t last_ts = 0;
  for (int i = 0; i < 10; ++i) {
    auto f = cam.Grab(Deadline(std::chrono::seconds(3)));
    ASSERT_TRUE(f.ok()) << f.status().ToString();
    cv::Mat rgb;
    if (f->complete && FrameToImage(*f, &rgb).ok()) ++ok;
    EXPECT_GT(f->camera_timestamp_ns, last_ts);
    last_ts = f->camera_timestamp_ns;
  }
  EXPECT_GE(ok, 8);
}

}  // namespace
}  // namespace hullcast::capture
