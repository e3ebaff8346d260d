#include "tests/unit/recon/synthetic_scenes.h"

#include <algorithm>
#include <cmath>

#include <tbb/parallel_for.h>

namespace hullcast::recon::testing {

Camera LookAtCamera(const Eigen::Vector3d& centre, const Eigen::Vector3d& target, double focal_px, int width,
                    int height, const Eigen::Vector3d& up) {
  Camera cam;
  cam.width = width;
  cam.height = height;
  cam.K << focal_px, 0, (width - 1) / 2.0, 0, focal_px, (height - 1) / 2.0, 0, 0, 1;
  const Eigen::Vector3d z = (target - centre).normalized();
  Eigen::Vector3d x = z.cross(up);
  if (x.norm() < 1e-9) x = z.cross(Eigen::Vector3d::UnitX());
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d R;
  R.row(0) = x.transpose();
  R.row(1) = y.transpose();
  R.row(2) = z.transpose();
  cam.cam_from_world.rotation = R;
  cam.cam_from_world.translation = -R * centre;
  return cam;
}

std::vector<Camera> RingRig(int n, double distance, double elevation_deg, double focal_px, int width, int height,
                            bool alternate_elevation) {
  std::vector<Camera> cams;
  for (int i = 0; i < n; ++i) {
    const double az = 2 * M_PI * i / n;
    double el = elevation_deg * M_PI / 180.0;
    if (alternate_elevation && (i % 2)) el = -0.5 * el;
    const Eigen::Vector3d c(distance * std::cos(el) * std::cos(az), distance * std::cos(el) * std::sin(az),
                            distance * std::sin(el));
    cams.push_back(LookAtCamera(c, Eigen::Vector3d::Zero(), focal_px, width, height));
  }
  return cams;
}

namespace {
// Nearest positive hit parameter, or a negative value when the ray misses.
double HitT(const Solid& s, const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
  const Eigen::Vector3d lo = s.rotation.transpose() * (o - s.centre);
  const Eigen::Vector3d ld = s.rotation.transpose() * d;
  if (s.kind == Solid::kEllipsoid) {
    const Eigen::Vector3d a = lo.cwiseQuotient(s.radii), b = ld.cwiseQuotient(s.radii);
    const double A = b.squaredNorm(), B = 2 * a.dot(b), C = a.squaredNorm() - 1;
    const double disc = B * B - 4 * A * C;
    if (disc < 0) return -1;
    const double t0 = (-B - std::sqrt(disc)) / (2 * A), t1 = (-B + std::sqrt(disc)) / (2 * A);
    return t0 > 0 ? t0 : t1 > 0 ? 0.0 : -1;
  }
  double t0 = -1e300, t1 = 1e300;
  for (int k = 0; k < 3; ++k) {
    if (ld[k] == 0) {
      if (std::abs(lo[k]) > s.radii[k]) return -1;
      continue;
    }
    double a = (-s.radii[k] - lo[k]) / ld[k], b = (s.radii[k] - lo[k]) / ld[k];
    if (a > b) std::swap(a, b);
    t0 = std::max(t0, a);
    t1 = std::min(t1, b);
  }
  if (!(t0 <= t1 && t1 > 0)) return -1;
  return std::max(t0, 0.0);
}

bool Hits(const Solid& s, const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
  const Eigen::Vector3d lo = s.rotation.transpose() * (o - s.centre);
  const Eigen::Vector3d ld = s.rotation.transpose() * d;
  if (s.kind == Solid::kEllipsoid) {
    const Eigen::Vector3d a = lo.cwiseQuotient(s.radii), b = ld.cwiseQuotient(s.radii);
    const double A = b.squaredNorm(), B = 2 * a.dot(b), C = a.squaredNorm() - 1;
    const double disc = B * B - 4 * A * C;
    if (disc < 0) return false;
    return (-B + std::sqrt(disc)) / (2 * A) > 0;
  }
  double t0 = -1e300, t1 = 1e300;
  for (int k = 0; k < 3; ++k) {
    if (ld[k] == 0) {
      if (std::abs(lo[k]) > s.radii[k]) return false;
      continue;
    }
    double a = (-s.radii[k] - lo[k]) / ld[k], b = (s.radii[k] - lo[k]) / ld[k];
    if (a > b) std::swap(a, b);
    t0 = std::max(t0, a);
    t1 = std::min(t1, b);
  }
  return t0 <= t1 && t1 > 0;
}

Eigen::Matrix3d RandomRotation(std::mt19937& rng) {
  std::normal_distribution<double> g;
  Eigen::Quaterniond q(g(rng), g(rng), g(rng), g(rng));
  q.normalize();
  return q.toRotationMatrix();
}
}  // namespace

cv::Mat RenderMask(const Shape& shape, const Camera& camera) {
  cv::Mat m(camera.height, camera.width, CV_8U, cv::Scalar(0));
  const Eigen::Matrix3d Rt = camera.cam_from_world.rotation.transpose();
  const Eigen::Matrix3d Kinv = camera.K.inverse();
  const Eigen::Vector3d o = camera.Center();
  // Only pixels inside the projected bounding boxes of the solids can be hit
  // (when every solid is in front of the camera).
  int x0 = 0, x1 = camera.width - 1, y0 = 0, y1 = camera.height - 1;
  {
    double bx0 = 1e300, bx1 = -1e300, by0 = 1e300, by1 = -1e300;
    bool front = true;
    for (const Solid& s : shape) {
      const double r = s.radii.maxCoeff() * 1.7321;
      for (int k = 0; k < 8; ++k) {
        const Eigen::Vector3d corner = s.centre + r * Eigen::Vector3d(k & 1 ? 1 : -1, k & 2 ? 1 : -1, k & 4 ? 1 : -1);
        const Eigen::Vector3d pc = camera.cam_from_world * corner;
        if (pc.z() <= 1e-9) {
          front = false;
          break;
        }
        const Eigen::Vector3d h = camera.K * pc;
        bx0 = std::min(bx0, h.x() / h.z());
        bx1 = std::max(bx1, h.x() / h.z());
        by0 = std::min(by0, h.y() / h.z());
        by1 = std::max(by1, h.y() / h.z());
      }
    }
    if (front) {
      x0 = std::max(0, int(std::floor(bx0)) - 1);
      x1 = std::min(camera.width - 1, int(std::ceil(bx1)) + 1);
      y0 = std::max(0, int(std::floor(by0)) - 1);
      y1 = std::min(camera.height - 1, int(std::ceil(by1)) + 1);
    }
  }
  if (x0 > x1 || y0 > y1) return m;
  tbb::parallel_for(y0, y1 + 1, [&](int y) {
    uint8_t* row = m.ptr<uint8_t>(y);
    for (int x = x0; x <= x1; ++x) {
      const Eigen::Vector3d d = Rt * (Kinv * Eigen::Vector3d(x, y, 1));
      for (const Solid& s : shape) {
        if (Hits(s, o, d)) {
          row[x] = 255;
          break;
        }
      }
    }
  });
  return m;
}

cv::Mat RenderColour(const Shape& shape, const std::vector<cv::Vec3b>& colours_rgb, const Camera& camera) {
  cv::Mat m(camera.height, camera.width, CV_8UC3, cv::Scalar(0, 0, 0));
  const Eigen::Matrix3d Rt = camera.cam_from_world.rotation.transpose();
  const Eigen::Matrix3d Kinv = camera.K.inverse();
  const Eigen::Vector3d o = camera.Center();
  tbb::parallel_for(0, camera.height, [&](int y) {
    cv::Vec3b* row = m.ptr<cv::Vec3b>(y);
    for (int x = 0; x < camera.width; ++x) {
      const Eigen::Vector3d d = Rt * (Kinv * Eigen::Vector3d(x, y, 1));
      double best = 1e300;
      for (size_t i = 0; i < shape.size(); ++i) {
        const double t = HitT(shape[i], o, d);
        if (t >= 0 && t < best) {
          best = t;
          const cv::Vec3b& c = colours_rgb[i % colours_rgb.size()];
          row[x] = cv::Vec3b(c[2], c[1], c[0]);
        }
      }
    }
  });
  return m;
}

Shape RandomShape(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0, 1);
  const int n = 1 + int(u(rng) * 4);
  Shape shape;
  for (int i = 0; i < n; ++i) {
    Solid s;
    s.kind = u(rng) < 0.7 ? Solid::kEllipsoid : Solid::kBox;
    s.centre = Eigen::Vector3d(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5) * 0.8;
    s.rotation = RandomRotation(rng);
    s.radii = Eigen::Vector3d(0.1 + 0.3 * u(rng), 0.1 + 0.3 * u(rng), 0.1 + 0.3 * u(rng));
    shape.push_back(s);
  }
  return shape;
}

Shape BlobbyFigure() {
  auto E = [](Eigen::Vector3d c, Eigen::Vector3d r, double tilt_x = 0, double tilt_y = 0) {
    Solid s;
    s.centre = c;
    s.radii = r;
    s.rotation = (Eigen::AngleAxisd(tilt_x, Eigen::Vector3d::UnitX()) *
                  Eigen::AngleAxisd(tilt_y, Eigen::Vector3d::UnitY())).toRotationMatrix();
    return s;
  };
  return {
      E({0, 0, 0.25}, {0.17, 0.11, 0.32}),                 // torso
      E({0, 0, 0.72}, {0.1, 0.11, 0.13}),                  // head
      E({0, 0, 0.55}, {0.05, 0.05, 0.06}),                 // neck
      E({-0.09, 0, -0.45}, {0.07, 0.07, 0.42}, 0, 0.08),   // legs
      E({0.09, 0.05, -0.45}, {0.07, 0.07, 0.42}, -0.25, -0.08),
      E({-0.3, 0, 0.32}, {0.05, 0.05, 0.3}, 0, 0.6),        // arms
      E({0.33, -0.05, 0.38}, {0.05, 0.05, 0.3}, 0.3, -0.9),
      E({-0.12, 0.02, -0.9}, {0.06, 0.12, 0.04}),          // feet
      E({0.12, 0.2, -0.88}, {0.06, 0.12, 0.04}),
  };
}

}  // namespace hullcast::recon::testing
