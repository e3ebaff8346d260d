#include "recon/finishing.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <csetjmp>
#include <cstdio>
#include <limits>

#include <embree3/rtcore.h>
#include <jpeglib.h>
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
  s.ms_scene = watch.ElapsedMs();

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

Camera ResampledCamera(const Camera& camera, double sx, double sy, int width, int height) {
  Camera c = camera;
  c.width = width;
  c.height = height;
  c.K(0, 0) *= sx;
  c.K(0, 1) *= sx;
  c.K(1, 1) *= sy;
  c.K(0, 2) = (camera.K(0, 2) + 0.5) * sx - 0.5;
  c.K(1, 2) = (camera.K(1, 2) + 0.5) * sy - 0.5;
  return c;
}

Camera DownscaledCamera(const Camera& full, int downscale) {
  if (downscale <= 1) return full;
  const int w = full.width / downscale, h = full.height / downscale;
  // The exact ratios: when W is not a multiple of s, cv::resize scales by w / W.
  return ResampledCamera(full, double(w) / full.width, double(h) / full.height, w, h);
}

PixelBox SilhouetteBox(const Silhouette& silhouette, double margin, int width, int height) {
  double x0 = std::numeric_limits<double>::infinity(), y0 = x0, x1 = -x0, y1 = -x0;
  for (const auto& polygon : silhouette) {
    for (const auto& p : polygon.outer) {
      x0 = std::min(x0, p.x());
      y0 = std::min(y0, p.y());
      x1 = std::max(x1, p.x());
      y1 = std::max(y1, p.y());
    }
  }
  if (!(x1 >= x0)) return {};
  PixelBox b;
  b.x0 = std::clamp(static_cast<int>(std::floor(x0 - margin)), 0, width);
  b.y0 = std::clamp(static_cast<int>(std::floor(y0 - margin)), 0, height);
  b.x1 = std::clamp(static_cast<int>(std::ceil(x1 + margin)) + 1, 0, width);
  b.y1 = std::clamp(static_cast<int>(std::ceil(y1 + margin)) + 1, 0, height);
  return b;
}

Status ColourDecodeOptions::Validate() const {
  if (scale != 1 && scale != 2 && scale != 4 && scale != 8) {
    return InvalidArgumentError("colour decode scale " + std::to_string(scale) + " is not 1, 2, 4 or 8");
  }
  if (region.x0 < 0 || region.y0 < 0) return InvalidArgumentError("colour decode region starts below 0");
  return Status::Ok();
}

namespace {

// libjpeg reports errors through error_exit, which must not return (the
// default one exits the process): jump back to the decode call instead.
struct JpegErrors {
  jpeg_error_mgr mgr;
  std::jmp_buf jump;
  char message[JMSG_LENGTH_MAX] = {};
};

void JpegErrorExit(j_common_ptr cinfo) {
  auto* e = reinterpret_cast<JpegErrors*>(cinfo->err);
  (*cinfo->err->format_message)(cinfo, e->message);
  std::longjmp(e->jump, 1);
}

void JpegQuiet(j_common_ptr, int) {}  // corrupt-data warnings: the size checks decide

// What one decode produced. Filled through a pointer so that nothing the
// decode changes lives in the frame that called setjmp.
struct JpegDecode {
  // In: the expected JPEG size, the scale, the wanted region in scaled pixels.
  int want_width = 0, want_height = 0, scale = 1;
  PixelBox region;  // empty = all
  // Out.
  std::string error;
  int jpeg_width = 0, jpeg_height = 0;
  int x_offset = 0, y_offset = 0;  // of `image` in the scaled image
  cv::Mat image;
};

// Everything between setjmp and the last libjpeg call; only `cinfo`,
// `errors` and `*d` are touched, none of them locals of this frame.
bool DecodeJpeg(std::string_view bytes, jpeg_decompress_struct* cinfo, JpegErrors* errors, JpegDecode* d) {
  cinfo->err = jpeg_std_error(&errors->mgr);
  errors->mgr.error_exit = JpegErrorExit;
  errors->mgr.emit_message = JpegQuiet;
  if (setjmp(errors->jump)) {
    d->error = errors->message;
    jpeg_destroy_decompress(cinfo);
    return false;
  }
  jpeg_create_decompress(cinfo);
  jpeg_mem_src(cinfo, reinterpret_cast<const unsigned char*>(bytes.data()), static_cast<unsigned long>(bytes.size()));
  jpeg_read_header(cinfo, TRUE);
  d->jpeg_width = static_cast<int>(cinfo->image_width);
  d->jpeg_height = static_cast<int>(cinfo->image_height);
  if (d->jpeg_width != d->want_width || d->jpeg_height != d->want_height) {
    jpeg_destroy_decompress(cinfo);
    return false;  // the caller words the size error
  }
  if (cinfo->jpeg_color_space == JCS_GRAYSCALE) {
    cinfo->out_color_space = JCS_GRAYSCALE;
  } else if (cinfo->num_components == 3) {
    cinfo->out_color_space = JCS_EXT_BGR;  // what ColourVertices samples, as cv::imdecode gives
  } else {
    d->error = "not 8-bit mono or colour";
    jpeg_destroy_decompress(cinfo);
    return false;
  }
  cinfo->scale_num = 1;
  cinfo->scale_denom = static_cast<unsigned>(d->scale);
  jpeg_start_decompress(cinfo);
  const int out_w = static_cast<int>(cinfo->output_width), out_h = static_cast<int>(cinfo->output_height);
  PixelBox r = d->region.empty() ? PixelBox{0, 0, out_w, out_h} : d->region;
  r.x0 = std::clamp(r.x0, 0, out_w);
  r.x1 = std::clamp(r.x1, r.x0, out_w);
  r.y0 = std::clamp(r.y0, 0, out_h);
  r.y1 = std::clamp(r.y1, r.y0, out_h);
  if (r.empty()) {
    d->error = "empty decode region";
    jpeg_destroy_decompress(cinfo);
    return false;
  }
  // jpeg_crop_scanline grows the columns to the iMCU grid (x_offset down,
  // width up); the crop's edge columns are upsampled from a replicated
  // neighbour (chroma is subsampled), so ask for one column more on each
  // side: the region's own pixels are then those of a whole decode.
  const int cx0 = std::max(0, r.x0 - 1), cx1 = std::min(out_w, r.x1 + 1);
  JDIMENSION x_offset = static_cast<JDIMENSION>(cx0), width = static_cast<JDIMENSION>(cx1 - cx0);
  if (width < cinfo->output_width) jpeg_crop_scanline(cinfo, &x_offset, &width);
  if (r.y0 > 0) jpeg_skip_scanlines(cinfo, static_cast<JDIMENSION>(r.y0));
  d->x_offset = static_cast<int>(x_offset);
  d->y_offset = r.y0;
  d->image.create(r.y1 - r.y0, static_cast<int>(cinfo->output_width), cinfo->output_components == 1 ? CV_8UC1 : CV_8UC3);
  while (static_cast<int>(cinfo->output_scanline) < r.y1) {
    JSAMPROW row = d->image.ptr<uint8_t>(static_cast<int>(cinfo->output_scanline) - r.y0);
    if (jpeg_read_scanlines(cinfo, &row, 1) != 1) {
      d->error = "truncated";
      jpeg_destroy_decompress(cinfo);
      return false;
    }
  }
  // The rows below the region are not needed: no jpeg_finish_decompress.
  jpeg_destroy_decompress(cinfo);
  return true;
}

}  // namespace

Result<ColourView> DecodeColourView(std::string_view jpeg, int downscale, const Camera& full,
                                    const ColourDecodeOptions& decode) {
  if (downscale < 1) return InvalidArgumentError("colour image: downscale " + std::to_string(downscale) + " below 1");
  HC_RETURN_IF_ERROR(decode.Validate());
  if (jpeg.empty()) return DataLossError("colour image: no bytes");
  // The JPEG's own camera (capture's INTER_AREA downscale), then libjpeg's
  // 1/scale, then the crop.
  const Camera sent = DownscaledCamera(full, downscale);
  JpegDecode d;
  d.want_width = sent.width;
  d.want_height = sent.height;
  d.scale = decode.scale;
  if (!decode.region.empty()) {
    // Full-size pixels → scaled pixels, conservatively (floor / ceil).
    const double sx = double(sent.width) / full.width / decode.scale;
    const double sy = double(sent.height) / full.height / decode.scale;
    d.region.x0 = static_cast<int>(std::floor((decode.region.x0 + 0.5) * sx - 0.5));
    d.region.y0 = static_cast<int>(std::floor((decode.region.y0 + 0.5) * sy - 0.5));
    d.region.x1 = static_cast<int>(std::ceil((decode.region.x1 + 0.5) * sx - 0.5)) + 1;
    d.region.y1 = static_cast<int>(std::ceil((decode.region.y1 + 0.5) * sy - 0.5)) + 1;
  }
  jpeg_decompress_struct cinfo;
  JpegErrors errors;
  if (!DecodeJpeg(jpeg, &cinfo, &errors, &d)) {
    if (!d.error.empty()) return DataLossError("colour image: " + d.error);
    return DataLossError("colour image: " + std::to_string(d.jpeg_width) + "x" + std::to_string(d.jpeg_height) +
                         " but the camera at downscale " + std::to_string(downscale) + " is " +
                         std::to_string(sent.width) + "x" + std::to_string(sent.height));
  }
  // libjpeg's scaled size rounds up; its pixel u averages the block
  // [u·s, u·s + s) of the JPEG, so the ratio is exactly 1/s.
  const int scaled_w = (sent.width + decode.scale - 1) / decode.scale;
  const int scaled_h = (sent.height + decode.scale - 1) / decode.scale;
  ColourView v;
  v.camera = decode.scale == 1 ? sent
                               : ResampledCamera(sent, 1.0 / decode.scale, 1.0 / decode.scale, scaled_w, scaled_h);
  v.camera.K(0, 2) -= d.x_offset;
  v.camera.K(1, 2) -= d.y_offset;
  v.camera.width = d.image.cols;
  v.camera.height = d.image.rows;
  v.image = std::move(d.image);
  return v;
}

namespace {

// One Embree device for every scene of the process (see MeshOccluder). Never
// released: scenes may be in use on any thread until the process exits.
RTCDevice SharedDevice() {
  static RTCDevice device = rtcNewDevice(nullptr);
  return device;
}

}  // namespace

struct MeshOccluder::Impl {
  RTCScene scene = nullptr;
  ~Impl() {
    if (scene) rtcReleaseScene(scene);
  }
};

MeshOccluder::MeshOccluder(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
MeshOccluder::~MeshOccluder() = default;

Result<std::unique_ptr<MeshOccluder>> MeshOccluder::Create(const TriangleMesh& mesh) {
  if (!mesh.IsConsistent()) return InvalidArgumentError("MeshOccluder: inconsistent mesh");
  RTCDevice device = SharedDevice();
  if (!device) return InternalError("Embree: rtcNewDevice failed");
  auto impl = std::make_unique<Impl>();
  impl->scene = rtcNewScene(device);
  if (!impl->scene) return InternalError("Embree: rtcNewScene failed");
  rtcSetSceneBuildQuality(impl->scene, RTC_BUILD_QUALITY_LOW);
  if (mesh.num_faces() > 0) {
    RTCGeometry geom = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    rtcSetGeometryBuildQuality(geom, RTC_BUILD_QUALITY_LOW);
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
