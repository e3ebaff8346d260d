#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "recon/contours.h"
#include "recon/epvh.h"
#include "recon/finishing.h"
#include "tests/unit/recon/synthetic_scenes.h"

namespace hullcast::recon {
namespace {

// Two spheres of different colours, one hiding parts of the other in several
// views: the median colour over the cameras that see a vertex (occlusion by
// ray casting) is its sphere's colour.
TEST(Finishing, MedianColourOverVisibleCameras) {
  testing::Solid a, b;
  a.centre = {-0.35, 0, 0};
  a.radii = Eigen::Vector3d::Constant(0.3);
  b.centre = {0.35, 0, 0};
  b.radii = Eigen::Vector3d::Constant(0.3);
  const testing::Shape shape{a, b};
  const std::vector<cv::Vec3b> colours{{200, 30, 30}, {30, 200, 30}};
  std::vector<Camera> cams = testing::RingRig(8, 3.0, 25, 300, 240, 240);
  std::vector<EpvhView> views;
  std::vector<cv::Mat> images;
  for (const Camera& c : cams) {
    auto contours = ExtractContours(testing::RenderMask(shape, c));
    ASSERT_TRUE(contours.ok());
    views.push_back({c, contours->silhouette});
    images.push_back(testing::RenderColour(shape, colours, c));
  }
  auto hull = ComputeEpvh(views);
  ASSERT_TRUE(hull.ok());
  TriangleMesh mesh = hull->mesh;
  auto s = ColourVertices(mesh, cams, images);
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  ASSERT_EQ(mesh.colors.size(), mesh.num_vertices());
  EXPECT_GT(s->occluded, 0u);
  EXPECT_GE(s->coloured, mesh.num_vertices() * 95 / 100);
  size_t right = 0;
  for (size_t v = 0; v < mesh.num_vertices(); ++v) {
    const auto& want = mesh.positions[v].x() < 0 ? colours[0] : colours[1];
    const Rgb8& got = mesh.colors[v];
    right += std::abs(got[0] - want[0]) < 40 && std::abs(got[1] - want[1]) < 40;
  }
  EXPECT_GE(double(right) / mesh.num_vertices(), 0.95);
  // Without occlusion handling the hidden sides would take the other colour:
  // check that some vertices were really decided by visibility.
  ColourOptions all_facing;
  all_facing.cos_min = -1;
  TriangleMesh m2 = hull->mesh;
  auto s2 = ColourVertices(m2, cams, images, all_facing);
  ASSERT_TRUE(s2.ok());
  EXPECT_GT(s2->occluded, s->occluded);
}

TEST(Finishing, RejectsMismatchedInputs) {
  TriangleMesh m;
  std::vector<Camera> cams(1);
  cams[0].width = 10;
  cams[0].height = 10;
  EXPECT_FALSE(ColourVertices(m, cams, {}).ok());
  EXPECT_FALSE(ColourVertices(m, cams, {cv::Mat(5, 5, CV_8UC3)}).ok());
  ColourOptions o;
  o.offset_ratio = -1;
  EXPECT_FALSE(o.Validate().ok());
}

// A camera for an image downscaled by s with area averaging: a full-size
// pixel x lands at (x + 0.5)/s − 0.5, checked on projections and on the image
// itself (the block an INTER_AREA pixel averages is centred where the camera says).
TEST(Finishing, DownscaledCameraMatchesAreaDownscaledImages) {
  Camera full = testing::LookAtCamera({3, 0.4, 1.2}, {0, 0, 0}, 410, 322, 243);
  full.distortion.coeffs[0] = -0.08;
  full.distortion.coeffs[1] = 0.01;
  for (int s : {1, 2, 3, 4}) {
    const Camera small = DownscaledCamera(full, s);
    EXPECT_EQ(small.width, 322 / s);
    EXPECT_EQ(small.height, 243 / s);
    for (const Eigen::Vector3d X : {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0.3, -0.2, 0.25), Eigen::Vector3d(-0.4, 0.5, -0.1)}) {
      const auto x = full.Project(X), u = small.Project(X);
      ASSERT_TRUE(x && u);
      // 322 and 243 are not multiples of every s: cv::resize scales by w / W.
      EXPECT_NEAR(u->x(), (x->x() + 0.5) * (322 / s) / 322.0 - 0.5, 1e-9);
      EXPECT_NEAR(u->y(), (x->y() + 0.5) * (243 / s) / 243.0 - 0.5, 1e-9);
    }
  }
  // A bright s×s block at full-size pixels [s·u, s·u + s) becomes exactly
  // pixel u of the INTER_AREA image when s divides the size, and the camera
  // maps the block's centre onto that pixel's centre.
  const int s = 3, u = 17, v = 11;
  cv::Mat img(243, 321, CV_8UC1, cv::Scalar(0));
  img(cv::Rect(s * u, s * v, s, s)).setTo(255);
  cv::Mat down;
  cv::resize(img, down, cv::Size(321 / s, 243 / s), 0, 0, cv::INTER_AREA);
  EXPECT_EQ(down.at<uint8_t>(v, u), 255);
  EXPECT_EQ(cv::countNonZero(down), 1);
  Camera exact = full;
  exact.width = 321;
  exact.distortion = {};
  const Camera small = DownscaledCamera(exact, s);
  const Eigen::Vector3d X = exact.Unproject(Eigen::Vector2d(s * u + (s - 1) / 2.0, s * v + (s - 1) / 2.0), 2.0);
  const auto p = small.Project(X);
  ASSERT_TRUE(p);
  EXPECT_NEAR(p->x(), u, 1e-9);
  EXPECT_NEAR(p->y(), v, 1e-9);
}

// A smooth, textured colour image (gradients and a few sharp blobs), as a JPEG.
std::string TexturedJpeg(int width, int height, int quality, cv::Mat* decoded) {
  cv::Mat bgr(height, width, CV_8UC3);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      bgr.at<cv::Vec3b>(y, x) = cv::Vec3b(uint8_t(40 + (150 * x) / width), uint8_t(30 + (180 * y) / height),
                                          uint8_t(128 + 100 * std::sin(0.05 * (x + 2 * y))));
    }
  }
  cv::circle(bgr, {width / 3, height / 2}, 9, cv::Scalar(250, 10, 10), cv::FILLED);
  cv::rectangle(bgr, cv::Rect(2 * width / 3, height / 4, 14, 20), cv::Scalar(5, 240, 30), cv::FILLED);
  std::vector<uint8_t> jpeg;
  EXPECT_TRUE(cv::imencode(".jpg", bgr, jpeg, {cv::IMWRITE_JPEG_QUALITY, quality}));
  const std::string bytes(jpeg.begin(), jpeg.end());
  *decoded = cv::imdecode(jpeg, cv::IMREAD_UNCHANGED);
  return bytes;
}

// Decoding only a region gives the same pixels as decoding everything (the
// rows above are skipped, the columns cropped to the iMCU grid), and the
// view's camera is shifted to the crop: a world point lands on the same
// pixel content.
TEST(Finishing, CroppedDecodeGivesTheSamePixelsAndAShiftedCamera) {
  const int W = 203, H = 157;  // not multiples of the 16-pixel iMCU
  Camera cam = testing::LookAtCamera({3, 0.2, 1}, {0, 0, 0}, 260, W, H);
  cam.distortion.coeffs[0] = -0.05;
  cv::Mat full;
  const std::string bytes = TexturedJpeg(W, H, 90, &full);
  ASSERT_FALSE(full.empty());
  for (const PixelBox box : {PixelBox{37, 21, 150, 130}, PixelBox{0, 0, W, H}, PixelBox{101, 60, 102, 61},
                             PixelBox{190, 140, 400, 400}}) {
    ColourDecodeOptions d;
    d.region = box;
    auto view = DecodeColourView(bytes, 1, cam, d);
    ASSERT_TRUE(view.ok()) << view.status().ToString();
    const int ox = static_cast<int>(std::lround(cam.K(0, 2) - view->camera.K(0, 2)));
    const int oy = static_cast<int>(std::lround(cam.K(1, 2) - view->camera.K(1, 2)));
    // The crop holds the region (clipped to the image) and lies inside the image.
    EXPECT_LE(ox, box.x0);
    EXPECT_LE(oy, box.y0);
    EXPECT_GE(ox + view->image.cols, std::min(box.x1, W));
    EXPECT_GE(oy + view->image.rows, std::min(box.y1, H));
    EXPECT_LE(ox + view->image.cols, W);
    EXPECT_LE(oy + view->image.rows, H);
    EXPECT_EQ(view->camera.width, view->image.cols);
    EXPECT_EQ(view->camera.height, view->image.rows);
    // The region's own pixels are those of the whole decode.
    const cv::Rect region(box.x0, box.y0, std::min(box.x1, W) - box.x0, std::min(box.y1, H) - box.y0);
    cv::Mat diff;
    cv::absdiff(view->image(region - cv::Point(ox, oy)), full(region), diff);
    double max_diff = 0;
    cv::minMaxLoc(diff.reshape(1), nullptr, &max_diff);
    EXPECT_EQ(max_diff, 0.0) << "box " << box.x0 << "," << box.y0;
    const Eigen::Vector3d X(0.05, -0.1, 0.08);
    const auto a = cam.Project(X), b = view->camera.Project(X);
    ASSERT_TRUE(a && b);
    EXPECT_NEAR(b->x(), a->x() - ox, 1e-9);
    EXPECT_NEAR(b->y(), a->y() - oy, 1e-9);
  }
  // Bad options are refused.
  ColourDecodeOptions bad;
  bad.scale = 3;
  EXPECT_EQ(DecodeColourView(bytes, 1, cam, bad).status().code(), StatusCode::kInvalidArgument);
}

// At 1/s libjpeg's pixel u is the mean of the JPEG's block [s·u, s·u + s):
// the camera scales by exactly 1/s with the footprints centred, so a world
// point samples the same colour in the reduced image as the block mean of
// the full one around it.
TEST(Finishing, ScaledDecodeAveragesBlocksWhereTheCameraSays) {
  const int W = 203, H = 157;
  const Camera cam = testing::LookAtCamera({3, 0.2, 1}, {0, 0, 0}, 260, W, H);
  cv::Mat full;
  const std::string bytes = TexturedJpeg(W, H, 95, &full);
  for (int s : {2, 4}) {
    ColourDecodeOptions d;
    d.scale = s;
    auto view = DecodeColourView(bytes, 1, cam, d);
    ASSERT_TRUE(view.ok()) << view.status().ToString();
    EXPECT_EQ(view->image.cols, (W + s - 1) / s);
    EXPECT_EQ(view->image.rows, (H + s - 1) / s);
    const Eigen::Vector3d X(0.1, 0.05, -0.02);
    const auto a = cam.Project(X), b = view->camera.Project(X);
    ASSERT_TRUE(a && b);
    EXPECT_NEAR(b->x(), (a->x() + 0.5) / s - 0.5, 1e-9);
    EXPECT_NEAR(b->y(), (a->y() + 0.5) / s - 0.5, 1e-9);
    // Away from the sharp blobs the block means agree within a few levels.
    double worst = 0;
    for (int v = 2; v < view->image.rows - 2; v += 3) {
      for (int u = 2; u < view->image.cols - 2; u += 3) {
        const cv::Rect block(u * s, v * s, s, s);
        if (block.br().x > W || block.br().y > H) continue;
        const cv::Scalar mean = cv::mean(full(block));
        const cv::Vec3b got = view->image.at<cv::Vec3b>(v, u);
        const bool sharp = std::abs(u * s - W / 3) < 14 || std::abs(u * s - 2 * W / 3) < 22;
        if (sharp) continue;
        for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(mean[c] - got[c]));
      }
    }
    EXPECT_LE(worst, 8.0) << "scale " << s;
  }
}

TEST(Finishing, SilhouetteBoxBoundsTheOuterRingsWithAMargin) {
  Silhouette sil(2);
  sil[0].outer = {{10.2, 20.5}, {30.7, 20.5}, {30.7, 40.1}};
  sil[0].holes = {{{15, 25}, {500, 25}, {15, 600}}};  // holes do not widen it
  sil[1].outer = {{50.5, 5.5}, {60, 5.5}, {60, 8}};
  const PixelBox b = SilhouetteBox(sil, 2.0, 64, 48);
  EXPECT_EQ(b.x0, 8);
  EXPECT_EQ(b.y0, 3);
  EXPECT_EQ(b.x1, 63);  // ceil(62) + 1, within the width
  EXPECT_EQ(b.y1, 44);  // ceil(42.1) + 1
  EXPECT_EQ(SilhouetteBox(sil, 100.0, 64, 48).x1, 64);
  EXPECT_TRUE(SilhouetteBox({}, 2.0, 64, 48).empty());
}

TEST(Finishing, DecodeColourViewChecksTheImage) {
  Camera cam = testing::LookAtCamera({3, 0, 1}, {0, 0, 0}, 300, 64, 48);
  cv::Mat bgr(24, 32, CV_8UC3, cv::Scalar(10, 20, 30));
  std::vector<uint8_t> jpeg;
  ASSERT_TRUE(cv::imencode(".jpg", bgr, jpeg));
  const std::string bytes(jpeg.begin(), jpeg.end());
  auto ok = DecodeColourView(bytes, 2, cam);
  ASSERT_TRUE(ok.ok()) << ok.status().ToString();
  EXPECT_EQ(ok->image.cols, 32);
  EXPECT_EQ(ok->camera.width, 32);
  EXPECT_EQ(ok->image.channels(), 3);
  EXPECT_EQ(DecodeColourView(bytes, 1, cam).status().code(), StatusCode::kDataLoss);  // 32×24 is not 64×48
  EXPECT_EQ(DecodeColourView(bytes, 0, cam).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(DecodeColourView("", 2, cam).status().code(), StatusCode::kDataLoss);
  EXPECT_EQ(DecodeColourView(bytes.substr(0, 40), 2, cam).status().code(), StatusCode::kDataLoss);
  EXPECT_EQ(DecodeColourView("\xFF\xD8\xFF\xE0 nonsense", 2, cam).status().code(), StatusCode::kDataLoss);
  // Mono8 JPEGs decode to one channel.
  cv::Mat grey(24, 32, CV_8UC1, cv::Scalar(77));
  ASSERT_TRUE(cv::imencode(".jpg", grey, jpeg));
  auto mono = DecodeColourView(std::string(jpeg.begin(), jpeg.end()), 2, cam);
  ASSERT_TRUE(mono.ok()) << mono.status().ToString();
  EXPECT_EQ(mono->image.channels(), 1);
  EXPECT_NEAR(mono->image.at<uint8_t>(10, 10), 77, 1);
}

}  // namespace
}  // namespace hullcast::recon
