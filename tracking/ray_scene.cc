#include "tracking/ray_scene.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>
#include <string>

#include <embree3/rtcore.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace hullcast::tracking {
namespace {

// One Embree device per process: creating a device starts its thread pool and
// costs milliseconds, more than a whole small scene build, so it is shared.
RTCDevice SharedDevice() {
  static RTCDevice device = [] {
    RTCDevice d = rtcNewDevice("verbose=0");
    return d;
  }();
  return device;
}

std::string DeviceErrorText(RTCDevice device) {
  const RTCError e = rtcGetDeviceError(device);
  return "embree error " + std::to_string(static_cast<int>(e));
}

}  // namespace

struct RayScene::Impl {
  RTCScene scene = nullptr;
  size_t triangles = 0;
  ~Impl() {
    if (scene) rtcReleaseScene(scene);
  }
};

RayScene::RayScene() : impl_(std::make_unique<Impl>()) {}
RayScene::~RayScene() = default;
RayScene::RayScene(RayScene&&) noexcept = default;
RayScene& RayScene::operator=(RayScene&&) noexcept = default;

Result<RayScene> RayScene::Build(const std::vector<Eigen::Vector3d>& positions,
                                 const std::vector<Triangle>& faces, bool fast_build) {
  RTCDevice device = SharedDevice();
  if (!device) return InternalError("embree: rtcNewDevice failed");
  RayScene out;
  out.impl_->scene = rtcNewScene(device);
  if (!out.impl_->scene) return InternalError("embree: rtcNewScene failed: " + DeviceErrorText(device));
  // Small scenes, rebuilt every frame: a compact, fast-to-build BVH.
  rtcSetSceneBuildQuality(out.impl_->scene, fast_build ? RTC_BUILD_QUALITY_LOW : RTC_BUILD_QUALITY_MEDIUM);
  rtcSetSceneFlags(out.impl_->scene, fast_build ? RTC_SCENE_FLAG_DYNAMIC | RTC_SCENE_FLAG_ROBUST : RTC_SCENE_FLAG_ROBUST);

  size_t valid_faces = 0;
  for (const Triangle& t : faces) {
    if (t[0].value < positions.size() && t[1].value < positions.size() && t[2].value < positions.size()) {
      ++valid_faces;
    }
  }
  if (!positions.empty() && valid_faces > 0) {
    RTCGeometry geom = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                           3 * sizeof(float), positions.size()));
    auto* ib = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                              3 * sizeof(uint32_t), valid_faces));
    if (!vb || !ib) {
      rtcReleaseGeometry(geom);
      return InternalError("embree: buffer allocation failed: " + DeviceErrorText(device));
    }
    for (size_t i = 0; i < positions.size(); ++i) {
      vb[3 * i + 0] = static_cast<float>(positions[i].x());
      vb[3 * i + 1] = static_cast<float>(positions[i].y());
      vb[3 * i + 2] = static_cast<float>(positions[i].z());
    }
    size_t k = 0;
    for (const Triangle& t : faces) {
      if (t[0].value < positions.size() && t[1].value < positions.size() && t[2].value < positions.size()) {
        ib[3 * k + 0] = t[0].value;
        ib[3 * k + 1] = t[1].value;
        ib[3 * k + 2] = t[2].value;
        ++k;
      }
    }
    if (fast_build) rtcSetGeometryBuildQuality(geom, RTC_BUILD_QUALITY_LOW);
    rtcCommitGeometry(geom);
    rtcAttachGeometry(out.impl_->scene, geom);
    rtcReleaseGeometry(geom);
  }
  rtcCommitScene(out.impl_->scene);
  if (rtcGetDeviceError(device) != RTC_ERROR_NONE) {
    return InternalError("embree: scene build failed");
  }
  out.impl_->triangles = valid_faces;
  return out;
}

size_t RayScene::num_triangles() const { return impl_->triangles; }

double RayScene::FirstHit(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double t_near,
                          double t_far) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRayHit rh;
  rh.ray.org_x = static_cast<float>(origin.x());
  rh.ray.org_y = static_cast<float>(origin.y());
  rh.ray.org_z = static_cast<float>(origin.z());
  rh.ray.dir_x = static_cast<float>(direction.x());
  rh.ray.dir_y = static_cast<float>(direction.y());
  rh.ray.dir_z = static_cast<float>(direction.z());
  rh.ray.tnear = static_cast<float>(t_near);
  rh.ray.tfar = std::isfinite(t_far) ? static_cast<float>(t_far) : std::numeric_limits<float>::infinity();
  rh.ray.mask = 0xFFFFFFFFu;
  rh.ray.flags = 0;
  rh.ray.time = 0.f;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(impl_->scene, &context, &rh);
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return std::numeric_limits<double>::infinity();
  return rh.ray.tfar;
}

void RayScene::FirstHitBatch(const std::vector<Eigen::Vector3d>& origins,
                             const std::vector<Eigen::Vector3d>& directions, double t_near,
                             std::vector<double>& distances) const {
  const size_t n = std::min(origins.size(), directions.size());
  distances.assign(n, std::numeric_limits<double>::infinity());
  if (n == 0) return;
  thread_local std::vector<RTCRayHit> rays;
  rays.resize(n);
  for (size_t i = 0; i < n; ++i) {
    RTCRayHit& rh = rays[i];
    rh.ray.org_x = static_cast<float>(origins[i].x());
    rh.ray.org_y = static_cast<float>(origins[i].y());
    rh.ray.org_z = static_cast<float>(origins[i].z());
    rh.ray.dir_x = static_cast<float>(directions[i].x());
    rh.ray.dir_y = static_cast<float>(directions[i].y());
    rh.ray.dir_z = static_cast<float>(directions[i].z());
    rh.ray.tnear = static_cast<float>(t_near);
    rh.ray.tfar = std::numeric_limits<float>::infinity();
    rh.ray.mask = 0xFFFFFFFFu;
    rh.ray.flags = 0;
    rh.ray.time = 0.f;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  }
  // Callers put the rays of one vertex (a cone around its inward normal) next
  // to each other: coherent enough for Embree's packet traversal. Rays are
  // independent: blocks of them are traced in parallel (oneTBB), each block
  // writing only its own rays, so the result is the serial one.
  RTCRayHit* data = rays.data();
  RTCScene scene = impl_->scene;
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 1024), [&](const tbb::blocked_range<size_t>& r) {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    rtcIntersect1M(scene, &context, data + r.begin(), static_cast<unsigned>(r.size()), sizeof(RTCRayHit));
  });
  for (size_t i = 0; i < n; ++i) {
    if (rays[i].hit.geomID != RTC_INVALID_GEOMETRY_ID) distances[i] = rays[i].ray.tfar;
  }
}

namespace {
// Fills an Embree ray for the segment from → to, shortened by margin at the end.
// Returns false when the segment is shorter than the margin (nothing can block it).
bool MakeSegmentRay(const Eigen::Vector3d& from, const Eigen::Vector3d& to, double margin, RTCRay& ray) {
  const Eigen::Vector3d d = to - from;
  const double len = d.norm();
  ray.org_x = static_cast<float>(from.x());
  ray.org_y = static_cast<float>(from.y());
  ray.org_z = static_cast<float>(from.z());
  ray.mask = 0xFFFFFFFFu;
  ray.flags = 0;
  ray.time = 0.f;
  ray.tnear = 0.f;
  if (len <= margin || len == 0.0) {
    ray.dir_x = 1.f;
    ray.dir_y = 0.f;
    ray.dir_z = 0.f;
    ray.tfar = -std::numeric_limits<float>::infinity();  // Embree skips rays with tfar < tnear
    return false;
  }
  const Eigen::Vector3d u = d / len;
  ray.dir_x = static_cast<float>(u.x());
  ray.dir_y = static_cast<float>(u.y());
  ray.dir_z = static_cast<float>(u.z());
  ray.tfar = static_cast<float>(len - margin);
  return true;
}
}  // namespace

bool RayScene::Occluded(const Eigen::Vector3d& from, const Eigen::Vector3d& to, double margin) const {
  RTCRay ray;
  if (!MakeSegmentRay(from, to, margin, ray)) return false;
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  rtcOccluded1(impl_->scene, &context, &ray);
  return ray.tfar == -std::numeric_limits<float>::infinity();
}

void RayScene::OccludedBatch(const Eigen::Vector3d& from, const std::vector<Eigen::Vector3d>& targets,
                             double margin, std::vector<uint8_t>& blocked) const {
  blocked.assign(targets.size(), 0);
  if (targets.empty()) return;
  thread_local std::vector<RTCRay> rays;
  thread_local std::vector<uint8_t> live;
  rays.resize(targets.size());
  live.resize(targets.size());
  for (size_t i = 0; i < targets.size(); ++i) live[i] = MakeSegmentRay(from, targets[i], margin, rays[i]);
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  // Coherent rays from one origin: let Embree group them into packets.
  context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  rtcOccluded1M(impl_->scene, &context, rays.data(), static_cast<unsigned>(rays.size()), sizeof(RTCRay));
  for (size_t i = 0; i < targets.size(); ++i) {
    blocked[i] = live[i] && rays[i].tfar == -std::numeric_limits<float>::infinity();
  }
}

}  // namespace hullcast::tracking
