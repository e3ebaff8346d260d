// Calibrated camera: image size, intrinsics K, OpenCV lens distortion and the
// pose cam_from_world. Pixel coordinates have their origin at the top-left
// corner of the top-left pixel's centre convention of OpenCV (pixel (0,0) centre
// is at (0,0)), x right, y down; camera frame x right, y down, z forward.
#pragma once

#include <array>
#include <optional>

#include <Eigen/Core>

#include "core/rigid3.h"
#include "core/status.h"

namespace hullcast {

// OpenCV's distortion model: k1 k2 p1 p2 k3 [k4 k5 k6] (rational model when
// k4..k6 are non-zero). Coefficients are in OpenCV's order.
struct Distortion {
  std::array<double, 8> coeffs{};  // k1 k2 p1 p2 k3 k4 k5 k6

  double k1() const { return coeffs[0]; }
  double k2() const { return coeffs[1]; }
  double p1() const { return coeffs[2]; }
  double p2() const { return coeffs[3]; }
  double k3() const { return coeffs[4]; }
  double k4() const { return coeffs[5]; }
  double k5() const { return coeffs[6]; }
  double k6() const { return coeffs[7]; }
  bool IsZero() const;
  bool IsRational() const { return coeffs[5] != 0 || coeffs[6] != 0 || coeffs[7] != 0; }

  // Normalised image coordinates (x/z, y/z) undistorted → distorted.
  Eigen::Vector2d Apply(const Eigen::Vector2d& undistorted) const;
  // Inverse of Apply by Gauss–Newton / fixed-point iteration (converges for
  // physically plausible lenses inside the image); returns the best estimate.
  Eigen::Vector2d Remove(const Eigen::Vector2d& distorted) const;
};

struct Camera {
  int width = 0;
  int height = 0;
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();  // fx s cx; 0 fy cy; 0 0 1
  Distortion distortion;
  Rigid3d cam_from_world;

  // Returns an error when the size is not positive, K is not upper triangular
  // with positive focal lengths, or the rotation is not orthonormal right-handed.
  Status Validate() const;

  Eigen::Vector3d Center() const;  // camera centre in world coordinates
  // World → pixel including distortion. Returns nullopt behind the camera (z <= 0).
  std::optional<Eigen::Vector2d> Project(const Eigen::Vector3d& point_in_world) const;
  // World → pixel of the pinhole part only (no distortion).
  std::optional<Eigen::Vector2d> ProjectPinhole(const Eigen::Vector3d& point_in_world) const;
  // Pixel (distorted) → point in world at the given depth along the optical axis.
  Eigen::Vector3d Unproject(const Eigen::Vector2d& pixel, double depth) const;
  // Pixel (distorted) → unit direction of its viewing ray in world coordinates.
  Eigen::Vector3d ViewingRay(const Eigen::Vector2d& pixel) const;
  // Distorted pixel → undistorted pixel (same K), and back.
  Eigen::Vector2d UndistortPixel(const Eigen::Vector2d& pixel) const;
  Eigen::Vector2d DistortPixel(const Eigen::Vector2d& pixel) const;
  // P = K [R | t] (pinhole part, world → pixel).
  Eigen::Matrix<double, 3, 4> ProjectionMatrix() const;
  bool InImage(const Eigen::Vector2d& pixel) const {
    return pixel.x() >= -0.5 && pixel.y() >= -0.5 && pixel.x() < width - 0.5 && pixel.y() < height - 0.5;
  }

  // Decomposes P = K [R | t] by RQ with positive focal lengths and det(R) = +1
  // (P is defined up to scale; the scale and sign are removed). Distortion zero.
  static Result<Camera> FromProjectionMatrix(const Eigen::Matrix<double, 3, 4>& P, int width, int height);
};

}  // namespace hullcast
