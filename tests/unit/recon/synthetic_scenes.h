// Synthetic shapes and camera rigs for the recon tests and the EPVH benchmark:
// unions of ellipsoids and boxes rendered to exact masks by ray casting, rigs
// in rings (optionally coplanar) looking at the origin. Test-only code.
#pragma once

#include <random>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "core/camera.h"

namespace hullcast::recon::testing {

struct Solid {
  enum Kind { kEllipsoid, kBox } kind = kEllipsoid;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // world_from_local
  Eigen::Vector3d radii = Eigen::Vector3d::Ones();         // semi-axes / half extents
};
using Shape = std::vector<Solid>;  // union

// Camera at `centre` looking at `target` (y of the image roughly along -up).
Camera LookAtCamera(const Eigen::Vector3d& centre, const Eigen::Vector3d& target, double focal_px, int width,
                    int height, const Eigen::Vector3d& up = Eigen::Vector3d::UnitZ());

// n cameras on a ring of radius `distance`, elevations alternating around
// `elevation_deg` (all at 0 → coplanar centres), looking at the origin.
std::vector<Camera> RingRig(int n, double distance, double elevation_deg, double focal_px, int width, int height,
                            bool alternate_elevation = true);

// Exact mask of the union (pixel centres whose ray hits a solid in front of the camera).
cv::Mat RenderMask(const Shape& shape, const Camera& camera);

// Colour image (BGR): each pixel takes the colour of the nearest solid its ray
// hits (colours[i] for shape[i], given as RGB), background black.
cv::Mat RenderColour(const Shape& shape, const std::vector<cv::Vec3b>& colours_rgb, const Camera& camera);

// Random union of 1–4 ellipsoids/boxes inside the unit ball.
Shape RandomShape(std::mt19937& rng);

// A blobby figure: a torso, head and limbs of ellipsoids (≈ human proportions,
// 1.8 units tall, centred at the origin).
Shape BlobbyFigure();

}  // namespace hullcast::recon::testing
