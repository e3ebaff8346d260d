#include "core/camera.h"

#include <cmath>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Geometry>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>

namespace hullcast {
namespace {

Eigen::Matrix3d RandomRotation(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
  return q.normalized().toRotationMatrix();
}

// A 640×480 camera looking at the origin from about 5 units away.
Camera MakeCamera(std::mt19937& rng, const Distortion& distortion, double skew = 0.0) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Camera c;
  c.width = 640;
  c.height = 480;
  c.K << 520.0 + 30 * u(rng), skew, 320.0 + 10 * u(rng), 0.0, 515.0 + 30 * u(rng), 240.0 + 10 * u(rng), 0, 0, 1;
  c.distortion = distortion;
  c.cam_from_world.rotation = RandomRotation(rng);
  c.cam_from_world.translation = Eigen::Vector3d(0.3 * u(rng), 0.3 * u(rng), 5.0 + u(rng));
  return c;
}

Distortion MakeDistortion(std::initializer_list<double> coeffs) {
  Distortion d;
  int i = 0;
  for (double c : coeffs) d.coeffs[i++] = c;
  return d;
}

// Plausible lenses: mild barrel, strong barrel with tangential terms, rational.
std::vector<Distortion> Lenses() {
  return {MakeDistortion({-0.12, 0.05, 0.001, -0.0005, 0.0}),
          MakeDistortion({-0.35, 0.15, 0.002, 0.001, -0.03}),
          MakeDistortion({0.08, -0.02, -0.001, 0.0015, 0.004}),
          MakeDistortion({-0.28, 0.09, 0.0008, -0.0012, 0.01, 0.05, -0.02, 0.01}),
          MakeDistortion({2.1, 0.8, 0.001, -0.002, 0.02, 2.4, 1.3, 0.1})};
}

cv::Mat ToCv(const Eigen::Matrix3d& m) {
  cv::Mat out;
  cv::eigen2cv(m, out);
  return out;
}

cv::Mat DistortionToCv(const Distortion& d) {
  const int n = d.IsRational() ? 8 : 5;
  cv::Mat out(1, n, CV_64F);
  for (int i = 0; i < n; ++i) out.at<double>(0, i) = d.coeffs[i];
  return out;
}

TEST(DistortionTest, ZeroIsIdentity) {
  Distortion d;
  EXPECT_TRUE(d.IsZero());
  EXPECT_FALSE(d.IsRational());
  const Eigen::Vector2d p(0.3, -0.2);
  EXPECT_EQ(d.Apply(p), p);
  EXPECT_EQ(d.Remove(p), p);
  d.coeffs[6] = 0.1;
  EXPECT_FALSE(d.IsZero());
  EXPECT_TRUE(d.IsRational());
}

TEST(DistortionTest, ProjectMatchesOpenCvProjectPoints) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (const Distortion& lens : Lenses()) {
    const Camera cam = MakeCamera(rng, lens);
    std::vector<cv::Point3d> object;
    std::vector<Eigen::Vector3d> points;
    for (int i = 0; i < 200; ++i) {
      points.emplace_back(1.5 * u(rng), 1.5 * u(rng), 1.5 * u(rng));
      object.emplace_back(points.back().x(), points.back().y(), points.back().z());
    }
    cv::Mat rvec;
    cv::Rodrigues(ToCv(cam.cam_from_world.rotation), rvec);
    const Eigen::Vector3d& t = cam.cam_from_world.translation;
    cv::Mat tvec = (cv::Mat_<double>(3, 1) << t.x(), t.y(), t.z());
    std::vector<cv::Point2d> image;
    cv::projectPoints(object, rvec, tvec, ToCv(cam.K), DistortionToCv(lens), image);
    for (size_t i = 0; i < points.size(); ++i) {
      const auto p = cam.Project(points[i]);
      ASSERT_TRUE(p.has_value());
      // Rodrigues round trip costs ~1e-15 rad; at 500 px focal length that is far below 1e-8 px.
      EXPECT_NEAR(p->x(), image[i].x, 1e-8) << "point " << i;
      EXPECT_NEAR(p->y(), image[i].y, 1e-8) << "point " << i;
    }
  }
}

TEST(DistortionTest, RemoveMatchesOpenCvUndistortPoints) {
  std::mt19937 rng(11);
  for (const Distortion& lens : Lenses()) {
    const Camera cam = MakeCamera(rng, lens);
    std::vector<cv::Point2d> pixels;
    for (int y = 0; y < cam.height; y += 40) {
      for (int x = 0; x < cam.width; x += 40) pixels.emplace_back(x, y);
    }
    std::vector<cv::Point2d> normalised;
    cv::undistortPoints(pixels, normalised, ToCv(cam.K), DistortionToCv(lens), cv::noArray(), cv::noArray(),
                        cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 1000, 1e-15));
    for (size_t i = 0; i < pixels.size(); ++i) {
      const Eigen::Vector2d pixel(pixels[i].x, pixels[i].y);
      const Eigen::Vector2d undistorted = cam.UndistortPixel(pixel);
      const Eigen::Vector3d n = cam.K.inverse() * Eigen::Vector3d(undistorted.x(), undistorted.y(), 1.0);
      // OpenCV's fixed-point iteration stops at its own tolerance; 1e-7 in
      // normalised units is ~5e-5 px.
      EXPECT_NEAR(n.x() / n.z(), normalised[i].x, 1e-7) << "pixel " << pixel.transpose();
      EXPECT_NEAR(n.y() / n.z(), normalised[i].y, 1e-7) << "pixel " << pixel.transpose();
    }
  }
}

TEST(DistortionTest, RemoveInvertsApplyOverTheWholeImage) {
  std::mt19937 rng(3);
  for (const Distortion& lens : Lenses()) {
    const Camera cam = MakeCamera(rng, lens);
    double worst = 0.0;
    // Every 8th pixel plus the four corners (the hardest points for barrel lenses).
    std::vector<Eigen::Vector2d> pixels = {{-0.5, -0.5}, {639.5, -0.5}, {-0.5, 479.5}, {639.5, 479.5}};
    for (int y = 0; y < cam.height; y += 8) {
      for (int x = 0; x < cam.width; x += 8) pixels.emplace_back(x, y);
    }
    for (const Eigen::Vector2d& pixel : pixels) {
      const Eigen::Vector2d back = cam.DistortPixel(cam.UndistortPixel(pixel));
      worst = std::max(worst, (back - pixel).norm());
    }
    EXPECT_LT(worst, 1e-9) << "lens k1=" << lens.k1();
  }
}

TEST(CameraTest, ProjectRejectsPointsBehindOrOnTheCameraPlane) {
  Camera cam;
  cam.width = 100;
  cam.height = 100;
  EXPECT_FALSE(cam.Project({0.1, 0.2, -1.0}).has_value());
  EXPECT_FALSE(cam.Project({0.1, 0.2, 0.0}).has_value());
  EXPECT_FALSE(cam.ProjectPinhole({0.1, 0.2, -1.0}).has_value());
  ASSERT_TRUE(cam.Project({0.1, 0.2, 1.0}).has_value());
  EXPECT_NEAR(cam.Project({0.1, 0.2, 2.0})->x(), 0.05, 1e-15);
}

TEST(CameraTest, UnprojectAndViewingRayInvertProject) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (const Distortion& lens : Lenses()) {
    const Camera cam = MakeCamera(rng, lens);
    ASSERT_TRUE(cam.Validate().ok()) << cam.Validate().ToString();
    for (int i = 0; i < 100; ++i) {
      const Eigen::Vector3d X(u(rng), u(rng), u(rng));
      const auto pixel = cam.Project(X);
      ASSERT_TRUE(pixel.has_value());
      const double depth = (cam.cam_from_world * X).z();
      EXPECT_LT((cam.Unproject(*pixel, depth) - X).norm(), 1e-9);
      const Eigen::Vector3d ray = cam.ViewingRay(*pixel);
      EXPECT_NEAR(ray.norm(), 1.0, 1e-14);
      const Eigen::Vector3d to_point = (X - cam.Center()).normalized();
      EXPECT_LT((ray - to_point).norm(), 1e-9);
    }
  }
}

TEST(CameraTest, CenterProjectsToZeroAndProjectionMatrixMatchesPinhole) {
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Camera cam = MakeCamera(rng, Lenses()[1], 0.7);
  const Eigen::Matrix<double, 3, 4> P = cam.ProjectionMatrix();
  EXPECT_LT((P * cam.Center().homogeneous()).norm(), 1e-9 * P.norm());
  for (int i = 0; i < 50; ++i) {
    const Eigen::Vector3d X(u(rng), u(rng), u(rng));
    const Eigen::Vector3d h = P * X.homogeneous();
    const auto pinhole = cam.ProjectPinhole(X);
    ASSERT_TRUE(pinhole.has_value());
    EXPECT_LT((h.head<2>() / h.z() - *pinhole).norm(), 1e-10);
    // Distortion moves the pixel, and UndistortPixel takes it back to the pinhole one.
    EXPECT_LT((cam.UndistortPixel(*cam.Project(X)) - *pinhole).norm(), 1e-9);
  }
}

TEST(CameraTest, ValidateNamesTheProblem) {
  Camera good;
  good.width = 640;
  good.height = 480;
  good.K << 500, 0, 320, 0, 500, 240, 0, 0, 1;
  EXPECT_TRUE(good.Validate().ok());

  Camera c = good;
  c.width = 0;
  EXPECT_NE(c.Validate().message().find("size"), std::string::npos);
  c = good;
  c.K(1, 1) = -500;
  EXPECT_NE(c.Validate().message().find("focal"), std::string::npos);
  c = good;
  c.K(2, 0) = 0.1;
  EXPECT_NE(c.Validate().message().find("upper triangular"), std::string::npos);
  c = good;
  c.cam_from_world.rotation(0, 1) = 0.3;
  EXPECT_NE(c.Validate().message().find("orthonormal"), std::string::npos);
  c = good;
  c.cam_from_world.rotation = Eigen::Vector3d(1, 1, -1).asDiagonal();
  EXPECT_NE(c.Validate().message().find("right-handed"), std::string::npos);
  c = good;
  c.distortion.coeffs[0] = NAN;
  EXPECT_FALSE(c.Validate().ok());
}

// |A - B| / |B| after scaling A onto B by least squares (P is defined up to scale).
double RelativeDifferenceUpToScale(const Eigen::Matrix<double, 3, 4>& a, const Eigen::Matrix<double, 3, 4>& b) {
  const double alpha = (a.cwiseProduct(b)).sum() / a.squaredNorm();
  return (alpha * a - b).norm() / b.norm();
}

TEST(CameraTest, FromProjectionMatrixRecoversRandomCameras) {
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 200; ++i) {
    const Camera cam = MakeCamera(rng, Distortion{}, 2.0 * u(rng));
    // Any non-zero scale, either sign.
    const double scale = (i % 2 ? -1.0 : 1.0) * std::pow(10.0, 4.0 * u(rng));
    const auto decomposed = Camera::FromProjectionMatrix(scale * cam.ProjectionMatrix(), 640, 480);
    ASSERT_TRUE(decomposed.ok()) << decomposed.status().ToString();
    EXPECT_TRUE(decomposed->Validate().ok()) << decomposed->Validate().ToString();
    EXPECT_LT((decomposed->K - cam.K).norm() / cam.K.norm(), 1e-12);
    EXPECT_LT((decomposed->cam_from_world.rotation - cam.cam_from_world.rotation).norm(), 1e-12);
    EXPECT_LT((decomposed->cam_from_world.translation - cam.cam_from_world.translation).norm(), 1e-11);
    EXPECT_EQ(decomposed->width, 640);
    EXPECT_EQ(decomposed->height, 480);
    EXPECT_TRUE(decomposed->distortion.IsZero());
  }
}

TEST(CameraTest, FromProjectionMatrixRejectsDegenerateMatrices) {
  Eigen::Matrix<double, 3, 4> P = Eigen::Matrix<double, 3, 4>::Zero();
  EXPECT_FALSE(Camera::FromProjectionMatrix(P, 10, 10).ok());
  P << 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 1;  // affine camera: singular left 3×3
  const auto affine = Camera::FromProjectionMatrix(P, 10, 10);
  ASSERT_FALSE(affine.ok());
  EXPECT_NE(affine.status().message().find("singular"), std::string::npos);
  P.setIdentity();
  P(1, 2) = NAN;
  EXPECT_FALSE(Camera::FromProjectionMatrix(P, 10, 10).ok());
}

// Acceptance (issue 2): every dino-sparse matrix decomposes into K with positive
// focal lengths and det R = +1, and K [R | t] reproduces P within 1e-9 relative.
TEST(CameraTest, DinoSparseMatricesRoundTrip) {
  for (int i = 0; i < 16; ++i) {
    char name[64];
    std::snprintf(name, sizeof(name), "../shared/data/dino-sparse/camera%04d.txt", i);
    std::ifstream in(name);
    ASSERT_TRUE(in) << name;
    Eigen::Matrix<double, 3, 4> P;
    for (int k = 0; k < 12; ++k) ASSERT_TRUE(in >> P(k / 4, k % 4)) << name;
    const auto cam = Camera::FromProjectionMatrix(P, 640, 480);
    ASSERT_TRUE(cam.ok()) << name << ": " << cam.status().ToString();
    EXPECT_TRUE(cam->Validate().ok()) << name << ": " << cam->Validate().ToString();
    EXPECT_GT(cam->K(0, 0), 0) << name;
    EXPECT_GT(cam->K(1, 1), 0) << name;
    EXPECT_NEAR(cam->cam_from_world.rotation.determinant(), 1.0, 1e-12) << name;
    EXPECT_LT(RelativeDifferenceUpToScale(cam->ProjectionMatrix(), P), 1e-9) << name;
    // The dino sits near the world origin in front of every camera.
    EXPECT_GT((cam->cam_from_world * Eigen::Vector3d::Zero()).z(), 0) << name;
    EXPECT_LT((P * cam->Center().homogeneous()).norm(), 1e-9 * P.norm()) << name;
  }
}

}  // namespace
}  // namespace hullcast
