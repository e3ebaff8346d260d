// Undistortion speed and accuracy: Camera::UndistortPixel (Newton with the
// analytic Jacobian) beside cv::undistortPoints with its default 5 fixed-point
// iterations and with iterations to convergence, on the same random pixels of a
// strong barrel lens; and Camera::Project beside cv::projectPoints. Every figure
// is printed beside its baseline run in this process, with the ratio.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <vector>

#include <Eigen/Core>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>

#include "core/camera.h"

namespace {

double NanosPer(std::chrono::steady_clock::time_point a, std::chrono::steady_clock::time_point b, size_t n) {
  return std::chrono::duration<double, std::nano>(b - a).count() / static_cast<double>(n);
}

}  // namespace

int main(int argc, char** argv) {
  size_t n = 200000;
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::strcmp(argv[i], "--points") == 0) n = std::strtoul(argv[i + 1], nullptr, 10);
  }
  hullcast::Camera cam;
  cam.width = 640;
  cam.height = 480;
  cam.K << 500, 0, 320, 0, 500, 240, 0, 0, 1;
  cam.distortion.coeffs = {-0.35, 0.15, 0.002, 0.001, -0.03, 0, 0, 0};

  std::mt19937 rng(1);
  std::uniform_real_distribution<double> ux(-0.5, 639.5), uy(-0.5, 479.5);
  std::vector<Eigen::Vector2d> pixels(n);
  std::vector<cv::Point2d> cv_pixels(n);
  for (size_t i = 0; i < n; ++i) {
    pixels[i] = {ux(rng), uy(rng)};
    cv_pixels[i] = {pixels[i].x(), pixels[i].y()};
  }
  cv::Mat K, D(1, 5, CV_64F);
  cv::eigen2cv(cam.K, K);
  for (int i = 0; i < 5; ++i) D.at<double>(0, i) = cam.distortion.coeffs[i];

  // Error = how far re-distorting the result lands from the input pixel.
  const auto worst_error = [&](const std::vector<Eigen::Vector2d>& undistorted) {
    double worst = 0;
    for (size_t i = 0; i < n; ++i) worst = std::max(worst, (cam.DistortPixel(undistorted[i]) - pixels[i]).norm());
    return worst;
  };

  std::vector<Eigen::Vector2d> ours(n);
  auto t0 = std::chrono::steady_clock::now();
  for (size_t i = 0; i < n; ++i) ours[i] = cam.UndistortPixel(pixels[i]);
  auto t1 = std::chrono::steady_clock::now();
  const double ours_ns = NanosPer(t0, t1, n);

  std::vector<cv::Point2d> out;
  t0 = std::chrono::steady_clock::now();
  cv::undistortPoints(cv_pixels, out, K, D, cv::noArray(), K);
  t1 = std::chrono::steady_clock::now();
  const double cv5_ns = NanosPer(t0, t1, n);
  std::vector<Eigen::Vector2d> cv5(n);
  for (size_t i = 0; i < n; ++i) cv5[i] = {out[i].x, out[i].y};

  t0 = std::chrono::steady_clock::now();
  cv::undistortPoints(cv_pixels, out, K, D, cv::noArray(), K,
                      cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-12));
  t1 = std::chrono::steady_clock::now();
  const double cvc_ns = NanosPer(t0, t1, n);
  std::vector<Eigen::Vector2d> cvc(n);
  for (size_t i = 0; i < n; ++i) cvc[i] = {out[i].x, out[i].y};

  std::printf("undistort %zu pixels, lens k1=-0.35 k2=0.15 p1=0.002 p2=0.001 k3=-0.03, 640x480\n", n);
  std::printf("  hullcast UndistortPixel (Newton)        %8.1f ns/pixel  worst error %.2e px\n", ours_ns,
              worst_error(ours));
  std::printf("  cv::undistortPoints default (5 iter)    %8.1f ns/pixel  worst error %.2e px  ratio %.2f\n", cv5_ns,
              worst_error(cv5), ours_ns / cv5_ns);
  std::printf("  cv::undistortPoints to eps 1e-12        %8.1f ns/pixel  worst error %.2e px  ratio %.2f\n", cvc_ns,
              worst_error(cvc), ours_ns / cvc_ns);

  // Projection with distortion.
  cam.cam_from_world.translation = {0, 0, 4};
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<Eigen::Vector3d> points(n);
  std::vector<cv::Point3d> cv_points(n);
  for (size_t i = 0; i < n; ++i) {
    points[i] = {u(rng), u(rng), u(rng)};
    cv_points[i] = {points[i].x(), points[i].y(), points[i].z()};
  }
  double sum = 0;
  t0 = std::chrono::steady_clock::now();
  for (size_t i = 0; i < n; ++i) sum += cam.Project(points[i])->x();
  t1 = std::chrono::steady_clock::now();
  const double proj_ns = NanosPer(t0, t1, n);
  std::vector<cv::Point2d> image;
  t0 = std::chrono::steady_clock::now();
  const cv::Mat rvec = cv::Mat::zeros(3, 1, CV_64F);
  const cv::Mat tvec = (cv::Mat_<double>(3, 1) << 0, 0, 4);
  cv::projectPoints(cv_points, rvec, tvec, K, D, image);
  t1 = std::chrono::steady_clock::now();
  const double cvproj_ns = NanosPer(t0, t1, n);
  double diff = 0;
  for (size_t i = 0; i < n; ++i) diff = std::max(diff, std::abs(image[i].x - cam.Project(points[i])->x()));
  std::printf("project %zu points\n  hullcast Project %8.1f ns/point   cv::projectPoints %8.1f ns/point  ratio %.2f"
              "  max |dx| %.1e px (checksum %.3f)\n",
              n, proj_ns, cvproj_ns, proj_ns / cvproj_ns, diff, sum);
  return 0;
}
