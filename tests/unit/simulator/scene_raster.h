// Test helpers for the simulator's ground truth: an independent rasteriser
// (pixel-centre coverage of every projected triangle, no Embree) and IoU.
#pragma once

#include <cmath>
#include <algorithm>
#include <functional>
#include <optional>

#include <Eigen/Core>
#include <opencv2/imgproc.hpp>

#include "core/camera.h"
#include "core/mesh.h"

namespace hullcast::sim::testing {

// Silhouette of `mesh`: a pixel is in when its centre lies inside some projected
// triangle (the union of a closed mesh's projected triangles is its silhouette),
// tested with edge functions in double precision — the rule a ray through the
// pixel centre follows, written independently of Embree. `project` maps a world
// point to a pixel (origin at the top-left pixel's centre) or nullopt behind the
// camera; such triangles are skipped (none in the tested rooms).
inline cv::Mat RasteriseSilhouette(const TriangleMesh& mesh, int width, int height,
                                   const std::function<std::optional<Eigen::Vector2d>(const Eigen::Vector3d&)>& project) {
  cv::Mat mask(height, width, CV_8UC1, cv::Scalar(0));
  std::vector<std::optional<Eigen::Vector2d>> px(mesh.num_vertices());
  for (size_t v = 0; v < mesh.num_vertices(); ++v) px[v] = project(mesh.positions[v]);
  for (const Triangle& f : mesh.faces) {
    const auto &pa = px[f[0].value], &pb = px[f[1].value], &pc = px[f[2].value];
    if (!pa || !pb || !pc) continue;
    Eigen::Vector2d a = *pa, b = *pb, c = *pc;
    double area = (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
    if (area == 0) continue;
    if (area < 0) std::swap(b, c);
    const int x0 = std::max(0, static_cast<int>(std::ceil(std::min({a.x(), b.x(), c.x()}))));
    const int x1 = std::min(width - 1, static_cast<int>(std::floor(std::max({a.x(), b.x(), c.x()}))));
    const int y0 = std::max(0, static_cast<int>(std::ceil(std::min({a.y(), b.y(), c.y()}))));
    const int y1 = std::min(height - 1, static_cast<int>(std::floor(std::max({a.y(), b.y(), c.y()}))));
    auto edge = [](const Eigen::Vector2d& p, const Eigen::Vector2d& q, double x, double y) {
      return (q.x() - p.x()) * (y - p.y()) - (q.y() - p.y()) * (x - p.x());
    };
    for (int y = y0; y <= y1; ++y) {
      uint8_t* row = mask.ptr<uint8_t>(y);
      for (int x = x0; x <= x1; ++x)
        if (edge(a, b, x, y) >= 0 && edge(b, c, x, y) >= 0 && edge(c, a, x, y) >= 0) row[x] = 255;
    }
  }
  return mask;
}

inline cv::Mat RasteriseWithMatrix(const TriangleMesh& mesh, const Eigen::Matrix<double, 3, 4>& P, int width,
                                   int height) {
  return RasteriseSilhouette(mesh, width, height, [&](const Eigen::Vector3d& x) -> std::optional<Eigen::Vector2d> {
    const Eigen::Vector3d q = P * x.homogeneous();
    if (q.z() <= 1e-9) return std::nullopt;
    return Eigen::Vector2d(q.x() / q.z(), q.y() / q.z());
  });
}

// Intersection over union of two binary masks (> 127 = in); 1 when both are empty.
inline double MaskIoU(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat ia = a > 127, ib = b > 127;
  const double inter = cv::countNonZero(ia & ib), uni = cv::countNonZero(ia | ib);
  return uni == 0 ? 1.0 : inter / uni;
}

}  // namespace hullcast::sim::testing
