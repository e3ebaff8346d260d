#include "recon/finishing.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>

#include <embree3/rtcore.h>
#include <opencv2/imgcodecs.hpp>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "core/clock.h"

namespace hullcast::recon {

Status ColourOptions::Validate() const {
  if (!(offset_ratio >= 0 && offset_ratio < 0.1)) return InvalidArgumentError("offset_ratio must be in [0, 0.1)");
  if (!(cos_min >= -1 && cos_min < 1)) return InvalidArgumentError("cos_min must be in [-1, 1)");
  return Status::Ok();
}

namespace {

bool Sample(const cv::Mat& img, const Eigen::Vector2d& p, std::array<float, 3>& rgb) {
  const double x = p.x(), y = p.y();
  if (x < 0 || y < 0 || x > img.cols - 1 || y > img.rows - 1) return false;
  const int x0 = std::min(int(x), img.cols - 2 < 0 ? 0 : img.cols - 2);
  const int y0 = std::min(int(y), img.rows - 2 < 0 ? 0 : img.rows - 2);
  const int x1 = std::min(x0 + 1, img.cols - 1), y1 = std::min(y0 + 1, img.rows - 1);
  const double fx = x - x0, fy = y - y0;
  const int ch = img.channels();
  for (int c = 0; c < 3; ++c) {
    const int k = ch == 1 ? 0 : 2 - c;  // BGR → RGB
    auto at = [&](int yy, int xx) { return double(img.ptr<uint8_t>(yy)[xx * ch + k]); };
    rgb[c] = float((1 - fy) * ((1 - fx) * at(y0, x0) + fx * at(y0, x1)) + fy * ((1 - fx) * at(y1, x0) + fx * at(y1, x1)));
  }
  return true;
}

}  // namespace

Result<ColourSummary> ColourVertices(TriangleMesh& mesh, const std::vector<Camera>& cameras,
                                     const std::vector<cv::Mat>& images, const ColourOptions& options) {
  HC_RETURN_IF_ERROR(options.Validate());
  if (cameras.size() != images.size()) return InvalidArgumentError("ColourVertices: cameras and images differ in number");
  for (size_t i = 0; i < images.size(); ++i) {
    const cv::Mat& im = images[i];
    if (im.empty() || im.depth() != CV_8U || (im.channels() != 1 && im.channels() != 3)) {
      return InvalidArgumentError("ColourVertices: image " + std::to_string(i) + " is not 8-bit mono or BGR");
    }
    if (im.cols != cameras[i].width || im.rows != cameras[i].height) {
      return InvalidArgumentError("ColourVertices: image " + std::to_string(i) + " does not match its camera size");
    }
  }
  Stopwatch watch;
  ColourSummary s;
  s.vertices = mesh.num_vertices();
  mesh.colors.assign(mesh.num_vertices(), options.unseen_colour);
  if (mesh.num_vertices() == 0 || mesh.num_faces() == 0) {
    s.unseen = s.vertices;
    s.ms = watch.ElapsedMs();
    return s;
  }
  mesh.ComputeVertexNormals();

  HC_ASSIGN_OR_RETURN(std::unique_ptr<MeshOccluder> occluder, MeshOccluder::Create(mesh));
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (const auto& p : mesh.positions) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const double offset = options.offset_ratio * (hi - lo).norm();

  std::vector<Eigen::Vector3d> centres;
  for (const Camera& c : cameras) centres.push_back(c.Center());
  std::atomic<size_t> rays{0}, occluded{0}, seen_total{0}, coloured{0};
  auto colour_vertex = [&](size_t v) {
    const Eigen::Vector3d& x = mesh.positions[v];
    const Eigen::Vector3d& n = mesh.normals[v];
    // Per-thread scratch: one heap allocation per thread, not per vertex.
    thread_local std::vector<std::array<float, 3>> samples;
    thread_local std::vector<float> ch;
    samples.clear();
    size_t local_rays = 0, local_occ = 0;
    for (size_t c = 0; c < cameras.size(); ++c) {
      const Eigen::Vector3d to = centres[c] - x;
      const double dist = to.norm();
      if (!(dist > 0) || n.dot(to) <= options.cos_min * dist) continue;
      const auto px = cameras[c].Project(x);
      if (!px || !cameras[c].InImage(*px)) continue;
      const Eigen::Vector3d org = x + offset * n;
      const Eigen::Vector3d to_centre = centres[c] - org;
      const double reach = to_centre.norm();
      const bool blocked = occluder->Occluded(org, to_centre / reach, reach);
      ++local_rays;
      if (blocked) {
        ++local_occ;
        continue;
      }
      // Sample a little inside the surface: hull vertices on a view's rim
      // project onto the silhouette edge, where bilinear samples mix in the
      // background; 1.5 pixel footprints inwards lands on the object.
      const double footprint = (cameras[c].cam_from_world * x).z() / cameras[c].K(0, 0);
      const auto inner = cameras[c].Project(x - 1.5 * footprint * n);
      std::array<float, 3> rgb;
      if (inner && Sample(images[c], *inner, rgb)) samples.push_back(rgb);
    }
    rays += local_rays;
    occluded += local_occ;
    if (samples.empty()) return;
    ++coloured;
    seen_total += samples.size();
    Rgb8 out;
    for (int k = 0; k < 3; ++k) {
      ch.clear();
      for (const auto& sm : samples) ch.push_back(sm[k]);
      const size_t mid = ch.size() / 2;
      std::nth_element(ch.begin(), ch.begin() + mid, ch.end());
      float m = ch[mid];
      if (ch.size() % 2 == 0) {
        const float lower = *std::max_element(ch.begin(), ch.begin() + mid);
        m = 0.5f * (m + lower);
      }
      out[k] = uint8_t(std::clamp(std::lround(m), 0L, 255L));
    }
    mesh.colors[v] = out;
  };
  if (options.parallel) {
    tbb::parallel_for(tbb::blocked_range<size_t>(0, mesh.num_vertices(), 256), [&](const tbb::blocked_range<size_t>& r) {
      for (size_t v = r.begin(); v != r.end(); ++v) colour_vertex(v);
    });
  } else {
    for (size_t v = 0; v < mesh.num_vertices(); ++v) colour_vertex(v);
  }
  s.rays = rays;
  s.occluded = occluded;
  s.coloured = coloured;
  s.unseen = s.vertices - s.coloured;
  s.mean_views = s.coloured ? double(seen_total) / s.coloured : 0.0;
  s.ms = watch.ElapsedMs();
  return s;
}

Camera DownscaledCamera(const Camera& full, int downscale) {
  Camera c = full;
  if (downscale <= 1) return c;
  c.width = full.width / downscale;
  c.height = full.height / downscale;
  // The exact ratios: when W is not a multiple of s, cv::resize scales by w / W.
  const double sx = double(c.width) / full.width, sy = double(c.height) / full.height;
  c.K(0, 0) *= sx;
  c.K(0, 1) *= sx;
  c.K(1, 1) *= sy;
  c.K(0, 2) = (full.K(0, 2) + 0.5) * sx - 0.5;
  c.K(1, 2) = (full.K(1, 2) + 0.5) * sy - 0.5;
  return c;
}

Result<ColourView> DecodeColourView(std::string_view jpeg, int downscale, const Camera& full) {
  if (downscale < 1) return InvalidArgumentError("colour image: downscale " + std::to_string(downscale) + " below 1");
  if (jpeg.empty()) return DataLossError("colour image: no bytes");
  ColourView v;
  v.camera = DownscaledCamera(full, downscale);
  const cv::Mat bytes(1, int(jpeg.size()), CV_8U, const_cast<char*>(jpeg.data()));
  try {
    v.image = cv::imdecode(bytes, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    return DataLossError(std::string("colour image: ") + e.what());
  }
  if (v.image.empty()) return DataLossError("colour image: JPEG does not decode");
  if (v.image.depth() != CV_8U || (v.image.channels() != 1 && v.image.channels() != 3)) {
    return DataLossError("colour image: not 8-bit mono or colour");
  }
  if (v.image.cols != v.camera.width || v.image.rows != v.camera.height) {
    return DataLossError("colour image: " + std::to_string(v.image.cols) + "x" + std::to_string(v.image.rows) +
                         " but the camera at downscale " + std::to_string(downscale) + " is " +
                         std::to_string(v.camera.width) + "x" + std::to_string(v.camera.height));
  }
  return v;
}

struct MeshOccluder::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  ~Impl() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }
};

MeshOccluder::MeshOccluder(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
MeshOccluder::~MeshOccluder() = default;

Result<std::unique_ptr<MeshOccluder>> MeshOccluder::Create(const TriangleMesh& mesh) {
  if (!mesh.IsConsistent()) return InvalidArgumentError("MeshOccluder: inconsistent mesh");
  auto impl = std::make_unique<Impl>();
  impl->device = rtcNewDevice(nullptr);
  if (!impl->device) return InternalError("Embree: rtcNewDevice failed");
  impl->scene = rtcNewScene(impl->device);
  if (mesh.num_faces() > 0) {
    RTCGeometry geom = rtcNewGeometry(impl->device, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                           3 * sizeof(float), mesh.num_vertices()));
    auto* ib = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                              3 * sizeof(unsigned), mesh.num_faces()));
    for (size_t i = 0; i < mesh.num_vertices(); ++i) {
      for (int k = 0; k < 3; ++k) vb[3 * i + k] = float(mesh.positions[i][k]);
    }
    for (size_t f = 0; f < mesh.num_faces(); ++f) {
      for (int k = 0; k < 3; ++k) ib[3 * f + k] = mesh.faces[f][k].value;
    }
    rtcCommitGeometry(geom);
    rtcAttachGeometry(impl->scene, geom);
    rtcReleaseGeometry(geom);
  }
  rtcCommitScene(impl->scene);
  return std::unique_ptr<MeshOccluder>(new MeshOccluder(std::move(impl)));
}

bool MeshOccluder::Occluded(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double tfar) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRay ray;
  ray.org_x = float(origin.x());
  ray.org_y = float(origin.y());
  ray.org_z = float(origin.z());
  ray.dir_x = float(direction.x());
  ray.dir_y = float(direction.y());
  ray.dir_z = float(direction.z());
  ray.tnear = 0.0f;
  ray.tfar = float(tfar);
  ray.mask = 0xFFFFFFFFu;
  ray.flags = 0;
  ray.time = 0;
  ray.id = 0;
  rtcOccluded1(impl_->scene, &ctx, &ray);
  return ray.tfar < 0;
}

}  // namespace hullcast::recon
