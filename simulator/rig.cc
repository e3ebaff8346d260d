#include "simulator/rig.h"

#include <cmath>

namespace hullcast::sim {
namespace {

Camera LookAt(const Eigen::Vector3d& centre, const Eigen::Vector3d& target, int width, int height) {
  const Eigen::Vector3d forward = (target - centre).normalized();
  Eigen::Vector3d up(0, 0, 1);
  if (std::abs(forward.dot(up)) > 0.999) up = Eigen::Vector3d(1, 0, 0);  // looking straight down
  const Eigen::Vector3d right = forward.cross(up).normalized();
  const Eigen::Vector3d down = forward.cross(right);
  Camera cam;
  cam.width = width;
  cam.height = height;
  cam.cam_from_world.rotation.row(0) = right;
  cam.cam_from_world.rotation.row(1) = down;
  cam.cam_from_world.rotation.row(2) = forward;
  cam.cam_from_world.translation = -(cam.cam_from_world.rotation * centre);
  return cam;
}

}  // namespace

std::vector<Camera> MakeCameraRig(const SimOptions& o, double capture_radius, double capture_height) {
  const Eigen::Vector3d target(0, 0, 0.5 * capture_height);
  const int n = o.num_cameras;
  std::vector<Eigen::Vector3d> centres;
  if (o.layout == "ring") {
    const std::vector<double> heights = o.ring_heights.empty() ? std::vector<double>{1.0, 2.2} : o.ring_heights;
    for (int i = 0; i < n; ++i) {
      const double a = 2 * M_PI * i / n;
      centres.push_back({o.ring_radius * std::cos(a), o.ring_radius * std::sin(a), heights[i % heights.size()]});
    }
  } else {
    // Dome: a Fibonacci spiral on the hemisphere of radius ring_radius, elevations
    // 12°..80° above the stage centre, so the views spread evenly.
    const double golden = M_PI * (3 - std::sqrt(5.0));
    const double z0 = std::sin(12 * M_PI / 180), z1 = std::sin(80 * M_PI / 180);
    for (int i = 0; i < n; ++i) {
      const double z = n == 1 ? z0 : z0 + (z1 - z0) * i / (n - 1);
      const double r = std::sqrt(1 - z * z), a = golden * i;
      centres.push_back(Eigen::Vector3d(0, 0, 0.3) + o.ring_radius * Eigen::Vector3d(r * std::cos(a), r * std::sin(a), z));
    }
  }
  // Points on the capture cylinder's boundary that must project inside the image.
  std::vector<Eigen::Vector3d> hull;
  for (int k = 0; k < 48; ++k) {
    const double a = 2 * M_PI * k / 48;
    for (double z : {0.0, 0.5 * capture_height, capture_height})
      hull.push_back({capture_radius * std::cos(a), capture_radius * std::sin(a), z});
  }
  std::vector<Camera> cams;
  for (const Eigen::Vector3d& c : centres) {
    Camera cam = LookAt(c, target, o.width, o.height);
    double f = o.focal_px;
    if (f <= 0) {
      f = 1e9;
      for (const Eigen::Vector3d& p : hull) {
        const Eigen::Vector3d q = cam.cam_from_world * p;
        if (q.z() <= 0.05) continue;
        const double ax = std::abs(q.x() / q.z()), ay = std::abs(q.y() / q.z());
        if (ax > 1e-9) f = std::min(f, 0.47 * o.width / ax);
        if (ay > 1e-9) f = std::min(f, 0.47 * o.height / ay);
      }
    }
    cam.K << f, 0, 0.5 * (o.width - 1), 0, f, 0.5 * (o.height - 1), 0, 0, 1;
    if (o.distortion) cam.distortion.coeffs = {-0.10, 0.025, 0.0006, -0.0004, 0, 0, 0, 0};
    cams.push_back(cam);
  }
  return cams;
}

}  // namespace hullcast::sim
