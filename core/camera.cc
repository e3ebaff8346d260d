#include "core/camera.h"

#include <cmath>
#include <sstream>

#include <Eigen/Dense>
#include <Eigen/QR>

namespace hullcast {

namespace {

// Radial factor a/b of OpenCV's rational model and its derivative in r².
struct RadialTerms {
  double factor;
  double d_factor_d_r2;
};

RadialTerms Radial(const Distortion& d, double r2) {
  const double r4 = r2 * r2;
  const double r6 = r4 * r2;
  const double a = 1.0 + d.k1() * r2 + d.k2() * r4 + d.k3() * r6;
  const double b = 1.0 + d.k4() * r2 + d.k5() * r4 + d.k6() * r6;
  const double da = d.k1() + 2.0 * d.k2() * r2 + 3.0 * d.k3() * r4;
  const double db = d.k4() + 2.0 * d.k5() * r2 + 3.0 * d.k6() * r4;
  return {a / b, (da * b - a * db) / (b * b)};
}

// Jacobian of Distortion::Apply at the undistorted point u.
Eigen::Matrix2d ApplyJacobian(const Distortion& d, const Eigen::Vector2d& u) {
  const double x = u.x(), y = u.y();
  const RadialTerms rt = Radial(d, x * x + y * y);
  const double p1 = d.p1(), p2 = d.p2();
  Eigen::Matrix2d j;
  j(0, 0) = rt.factor + 2.0 * x * x * rt.d_factor_d_r2 + 2.0 * p1 * y + 6.0 * p2 * x;
  j(0, 1) = 2.0 * x * y * rt.d_factor_d_r2 + 2.0 * p1 * x + 2.0 * p2 * y;
  j(1, 0) = 2.0 * x * y * rt.d_factor_d_r2 + 2.0 * p1 * x + 2.0 * p2 * y;
  j(1, 1) = rt.factor + 2.0 * y * y * rt.d_factor_d_r2 + 6.0 * p1 * y + 2.0 * p2 * x;
  return j;
}

bool AllFinite(const Eigen::MatrixXd& m) { return m.allFinite(); }

std::string FormatMatrix(const Eigen::MatrixXd& m) {
  std::ostringstream os;
  os.precision(6);
  os << "[";
  for (int r = 0; r < m.rows(); ++r) {
    if (r) os << "; ";
    for (int c = 0; c < m.cols(); ++c) os << (c ? " " : "") << m(r, c);
  }
  os << "]";
  return os.str();
}

// Normalised image coordinates of a pixel: K⁻¹ (u, v, 1), dehomogenised.
Eigen::Vector2d PixelToNormalised(const Eigen::Matrix3d& K, const Eigen::Vector2d& pixel) {
  // K is upper triangular (Validate), so back substitution is exact and cheap.
  const Eigen::Vector3d n =
      K.triangularView<Eigen::Upper>().solve(Eigen::Vector3d(pixel.x(), pixel.y(), 1.0));
  return n.head<2>() / n.z();
}

Eigen::Vector2d NormalisedToPixel(const Eigen::Matrix3d& K, const Eigen::Vector2d& n) {
  const Eigen::Vector3d p = K * Eigen::Vector3d(n.x(), n.y(), 1.0);
  return p.head<2>() / p.z();
}

}  // namespace

bool Distortion::IsZero() const {
  for (double c : coeffs) {
    if (c != 0.0) return false;
  }
  return true;
}

Eigen::Vector2d Distortion::Apply(const Eigen::Vector2d& undistorted) const {
  const double x = undistorted.x(), y = undistorted.y();
  const double r2 = x * x + y * y;
  const double radial = Radial(*this, r2).factor;
  const double p1 = this->p1(), p2 = this->p2();
  // OpenCV's model (Brown–Conrady radial + tangential, rational radial term).
  return {x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x),
          y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y};
}

Eigen::Vector2d Distortion::Remove(const Eigen::Vector2d& distorted) const {
  if (IsZero()) return distorted;
  // Newton's method on Apply(u) = distorted with the analytic Jacobian, started
  // at the distorted point, with a backtracking step so that a step that would
  // overshoot (strong barrel distortion near the image corners) is shortened
  // instead of diverging. OpenCV's undistortPoints uses a plain fixed-point
  // iteration (5 steps by default), which is less accurate near the border.
  Eigen::Vector2d u = distorted;
  Eigen::Vector2d residual = Apply(u) - distorted;
  double err = residual.squaredNorm();
  // Converged once the residual is at rounding level of the coordinates.
  const double tol = 4e-16 * (1.0 + distorted.norm());
  const double tol2 = tol * tol;
  constexpr int kMaxIterations = 50;
  for (int it = 0; it < kMaxIterations && err > tol2; ++it) {
    const Eigen::Matrix2d j = ApplyJacobian(*this, u);
    const double det = j.determinant();
    Eigen::Vector2d step;
    if (std::isfinite(det) && std::abs(det) > 1e-12) {
      step = j.inverse() * residual;
    } else {
      step = residual;  // fixed-point step where the Jacobian degenerates
    }
    // Newton converges quadratically: a step at rounding level means u is as
    // good as double precision allows (trying to shorten it would only burn
    // backtracking iterations on rounding noise).
    if (step.norm() <= 1e-15 * (1.0 + u.norm())) {
      const Eigen::Vector2d candidate = u - step;
      if ((Apply(candidate) - distorted).squaredNorm() <= err) u = candidate;
      break;
    }
    double scale = 1.0;
    bool improved = false;
    for (int halving = 0; halving < 20; ++halving) {
      const Eigen::Vector2d candidate = u - scale * step;
      const Eigen::Vector2d r = Apply(candidate) - distorted;
      const double e = r.squaredNorm();
      if (std::isfinite(e) && e < err) {
        u = candidate;
        residual = r;
        err = e;
        improved = true;
        break;
      }
      scale *= 0.5;
    }
    if (!improved) break;  // at the attainable precision (or stuck): keep the best estimate
  }
  return u;
}

Status Camera::Validate() const {
  if (width <= 0 || height <= 0) {
    return InvalidArgumentError("image size " + std::to_string(width) + "x" + std::to_string(height) +
                                " is not positive");
  }
  if (!AllFinite(K)) return InvalidArgumentError("K " + FormatMatrix(K) + " is not finite");
  if (K(1, 0) != 0.0 || K(2, 0) != 0.0 || K(2, 1) != 0.0) {
    return InvalidArgumentError("K " + FormatMatrix(K) + " is not upper triangular");
  }
  if (std::abs(K(2, 2) - 1.0) > 1e-12) {
    return InvalidArgumentError("K " + FormatMatrix(K) + ": K(2,2) must be 1");
  }
  if (!(K(0, 0) > 0.0) || !(K(1, 1) > 0.0)) {
    return InvalidArgumentError("K " + FormatMatrix(K) + ": focal lengths must be positive");
  }
  for (double c : distortion.coeffs) {
    if (!std::isfinite(c)) return InvalidArgumentError("distortion coefficients are not finite");
  }
  const Eigen::Matrix3d& R = cam_from_world.rotation;
  if (!AllFinite(R) || !cam_from_world.translation.allFinite()) {
    return InvalidArgumentError("pose is not finite");
  }
  const double orth = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (orth > 1e-6) {
    return InvalidArgumentError("rotation " + FormatMatrix(R) + " is not orthonormal (|RᵀR − I| = " +
                                std::to_string(orth) + ")");
  }
  if (R.determinant() < 0) {
    return InvalidArgumentError("rotation " + FormatMatrix(R) + " is not right-handed (det = " +
                                std::to_string(R.determinant()) + ")");
  }
  return Status::Ok();
}

Eigen::Vector3d Camera::Center() const {
  return -(cam_from_world.rotation.transpose() * cam_from_world.translation);
}

std::optional<Eigen::Vector2d> Camera::Project(const Eigen::Vector3d& point_in_world) const {
  const Eigen::Vector3d p = cam_from_world * point_in_world;
  if (!(p.z() > 0.0)) return std::nullopt;
  return NormalisedToPixel(K, distortion.Apply(p.head<2>() / p.z()));
}

std::optional<Eigen::Vector2d> Camera::ProjectPinhole(const Eigen::Vector3d& point_in_world) const {
  const Eigen::Vector3d p = cam_from_world * point_in_world;
  if (!(p.z() > 0.0)) return std::nullopt;
  return NormalisedToPixel(K, p.head<2>() / p.z());
}

Eigen::Vector3d Camera::Unproject(const Eigen::Vector2d& pixel, double depth) const {
  const Eigen::Vector2d n = distortion.Remove(PixelToNormalised(K, pixel));
  const Eigen::Vector3d point_in_cam(n.x() * depth, n.y() * depth, depth);
  return cam_from_world.rotation.transpose() * (point_in_cam - cam_from_world.translation);
}

Eigen::Vector3d Camera::ViewingRay(const Eigen::Vector2d& pixel) const {
  const Eigen::Vector2d n = distortion.Remove(PixelToNormalised(K, pixel));
  return (cam_from_world.rotation.transpose() * Eigen::Vector3d(n.x(), n.y(), 1.0)).normalized();
}

Eigen::Vector2d Camera::UndistortPixel(const Eigen::Vector2d& pixel) const {
  if (distortion.IsZero()) return pixel;
  return NormalisedToPixel(K, distortion.Remove(PixelToNormalised(K, pixel)));
}

Eigen::Vector2d Camera::DistortPixel(const Eigen::Vector2d& pixel) const {
  if (distortion.IsZero()) return pixel;
  return NormalisedToPixel(K, distortion.Apply(PixelToNormalised(K, pixel)));
}

Eigen::Matrix<double, 3, 4> Camera::ProjectionMatrix() const { return K * cam_from_world.ToMatrix(); }

Result<Camera> Camera::FromProjectionMatrix(const Eigen::Matrix<double, 3, 4>& P_in, int width, int height) {
  if (!P_in.allFinite()) return InvalidArgumentError("projection matrix is not finite");
  const double norm = P_in.norm();
  if (!(norm > 0.0)) return InvalidArgumentError("projection matrix is zero");
  // Work on P / |P| so the singularity test below is scale-free.
  Eigen::Matrix<double, 3, 4> P = P_in / norm;
  Eigen::Matrix3d M = P.leftCols<3>();
  const double det = M.determinant();
  // |det M| ≤ (|M|_F² / 3)^{3/2} ≤ 0.2 here; a tiny value means rank < 3 (a
  // camera at infinity or a degenerate matrix), which has no K [R | t] form.
  if (!std::isfinite(det) || std::abs(det) < 1e-12) {
    return InvalidArgumentError("projection matrix has a singular left 3x3 (det = " + std::to_string(det) +
                                " after normalising scale)");
  }
  // det M = det K · det R with det K = fx·fy > 0 and det R = +1, so the sign of
  // P that puts the scene in front of the camera is the one with det M > 0.
  if (det < 0) {
    P = -P;
    M = -M;
  }
  // RQ decomposition M = K R from a QR of the row-reversed transpose
  // (Hartley & Zisserman, "Multiple View Geometry", §A4.1.1): with E the
  // exchange matrix, (E M)ᵀ = Q U gives M = (E Uᵀ E)(E Qᵀ), where E Uᵀ E is
  // upper triangular and E Qᵀ orthogonal.
  Eigen::Matrix3d E = Eigen::Matrix3d::Zero();
  E(0, 2) = E(1, 1) = E(2, 0) = 1.0;
  const Eigen::HouseholderQR<Eigen::Matrix3d> qr((E * M).transpose());
  const Eigen::Matrix3d Q = qr.householderQ();
  const Eigen::Matrix3d U = qr.matrixQR().triangularView<Eigen::Upper>();
  Eigen::Matrix3d Kraw = E * U.transpose() * E;
  Eigen::Matrix3d R = E * Q.transpose();
  // Make the diagonal of K positive: K R = (K D)(D R) for D = diag(±1).
  for (int i = 0; i < 3; ++i) {
    if (Kraw(i, i) < 0) {
      Kraw.col(i) = -Kraw.col(i);
      R.row(i) = -R.row(i);
    }
  }
  if (R.determinant() < 0) {
    // Cannot happen with det M > 0 and a positive diagonal; guards rounding.
    return InternalError("RQ decomposition gave a left-handed rotation");
  }
  // t from the last column: p4 = K_raw t.
  const Eigen::Vector3d t = Kraw.triangularView<Eigen::Upper>().solve(P.col(3));
  Eigen::Matrix3d K = Kraw / Kraw(2, 2);
  K(1, 0) = K(2, 0) = K(2, 1) = 0.0;
  K(2, 2) = 1.0;

  Camera camera;
  camera.width = width;
  camera.height = height;
  camera.K = K;
  camera.cam_from_world.rotation = R;
  camera.cam_from_world.translation = t;
  return camera;
}

}  // namespace hullcast
