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
}

}  // namespace
}  // namespace hullcast::recon
