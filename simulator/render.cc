#include "simulator/render.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>

#include <tbb/parallel_for.h>

#include "core/log.h"
#include "simulator/render_expose.h"
#include "simulator/rig.h"

namespace hullcast::sim {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr int kTile = 4;  // 4×4 pixels = one 16-ray packet

// Lighting of the studio: a key light (point source, casts the shadows) and an
// ambient term; chroma-green stage albedos.
const Eigen::Vector3f kKeyLight(3.0f, -1.2f, 2.6f);
constexpr float kAmbient = 0.38f;
constexpr float kKey = 0.80f;
const Eigen::Vector3f kFloorAlbedo(0.13f, 0.58f, 0.20f);
const Eigen::Vector3f kBackdropAlbedo(0.10f, 0.66f, 0.22f);
const Eigen::Vector3f kOutsideAlbedo(0.16f, 0.16f, 0.17f);  // above the backdrop: the dark studio
const Eigen::Vector3f kAlbedo[3] = {kFloorAlbedo, kBackdropAlbedo, kOutsideAlbedo};

inline uint64_t SplitMix(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// 65536 standard normal samples (Box–Muller from a fixed SplitMix stream):
// sensor noise looks up three of them per pixel with one 64-bit hash of (seed,
// frame, camera, pixel), so noise is reproducible per frame and camera and costs
// one hash per pixel.
const float* GaussTable() {
  static const std::vector<float> table = [] {
    std::vector<float> t(65536);
    for (size_t i = 0; i < t.size(); i += 2) {
      const double u1 = ((SplitMix(i * 2 + 1) >> 11) + 1.0) / 9007199254740993.0;
      const double u2 = (SplitMix(i * 2 + 2) >> 11) / 9007199254740992.0;
      const double r = std::sqrt(-2.0 * std::log(u1));
      t[i] = static_cast<float>(r * std::cos(2 * M_PI * u2));
      t[i + 1] = static_cast<float>(r * std::sin(2 * M_PI * u2));
    }
    return t;
  }();
  return table.data();
}

// Budget of pixels (all cameras) for which the static stage is precomputed.
constexpr size_t kStageCachePixels = 4u << 20;

// Stage hit of a ray starting inside the backdrop cylinder: floor (z = 0) or
// cylinder wall; t = kInf when it leaves above the backdrop.
inline void StageHit(const Eigen::Vector3f& o, const Eigen::Vector3f& d, float* t_out, Eigen::Vector3f* normal,
                     Eigen::Vector3f* albedo) {
  float t = kInf;
  if (d.z() < 0) {
    const float tf = -o.z() / d.z();
    const float x = o.x() + tf * d.x(), y = o.y() + tf * d.y();
    if (x * x + y * y <= static_cast<float>(kBackdropRadius * kBackdropRadius)) {
      t = tf;
      *normal = Eigen::Vector3f(0, 0, 1);
      *albedo = kFloorAlbedo;
    }
  }
  if (t == kInf) {
    const float a = d.x() * d.x() + d.y() * d.y();
    if (a > 0) {
      const float b = o.x() * d.x() + o.y() * d.y();
      const float c = o.x() * o.x() + o.y() * o.y() - static_cast<float>(kBackdropRadius * kBackdropRadius);
      const float disc = b * b - a * c;
      if (disc >= 0) {
        const float tc = (-b + std::sqrt(disc)) / a;
        const float z = o.z() + tc * d.z();
        if (tc > 0 && z >= 0 && z <= static_cast<float>(kBackdropHeight)) {
          t = tc;
          const Eigen::Vector3f p = o + tc * d;
          *normal = Eigen::Vector3f(-p.x(), -p.y(), 0).normalized();
          *albedo = kBackdropAlbedo;
        }
      }
    }
  }
  if (t == kInf) *albedo = kOutsideAlbedo;
  *t_out = t;
}

inline bool RayHitsBox(const Eigen::Vector3f& o, const Eigen::Vector3f& d, float tmax, const Eigen::Vector3f& lo,
                       const Eigen::Vector3f& hi) {
  float t0 = 0, t1 = tmax;
  for (int k = 0; k < 3; ++k) {
    const float inv = 1.0f / d[k];
    float a = (lo[k] - o[k]) * inv, b = (hi[k] - o[k]) * inv;
    if (a > b) std::swap(a, b);
    t0 = std::max(t0, a);
    t1 = std::min(t1, b);
    if (t0 > t1) return false;
  }
  return true;
}

}  // namespace

struct Renderer::CameraData {
  Eigen::Vector3f centre;
  Eigen::Matrix3f world_from_cam;
  float fx, fy, cx, cy, skew;
  std::vector<float> rays;  // with distortion: undistorted normalised (x, y) per pixel
  // The stage is static: per pixel the shadow-ray origin on it (x, y, z) and its
  // key-light factor N·L (0 when facing away; < 0 marks "above the backdrop"),
  // and its albedo index. Empty when over the pixel budget (computed per frame).
  std::vector<float> stage;     // 4 per pixel
  std::vector<float> stage_light;  // per pixel: ambient + key light of the unshadowed stage (ExposeRowArgs::light)
  std::vector<uint8_t> material;
  std::vector<uint16_t> light_cell;  // per pixel: LightCells cell of its shadow ray (lit stage points)
  // Per 4×4 tile (row-major, ceil(w/4) per row): the distinct light cells of
  // its lit stage pixels, up to kTileCells of them (count kTileCells + 1: more,
  // look at every pixel), so the per-frame test of a stage tile reads one or
  // two cells instead of 16 pixels.
  static constexpr int kTileCells = 3;
  std::vector<std::array<uint16_t, kTileCells>> tile_cells;
  std::vector<uint8_t> tile_cell_count;
};

int LightCells::CellOf(const Eigen::Vector3f& u) {
  const float ax = std::abs(u.x()), ay = std::abs(u.y()), az = std::abs(u.z());
  const int a = ax >= ay && ax >= az ? 0 : (ay >= az ? 1 : 2);
  const int face = 2 * a + (u[a] < 0 ? 1 : 0);
  const float inv = 1.0f / std::abs(u[a]);
  const auto cell = [](float f) { return std::clamp(static_cast<int>((f + 1.0f) * 0.5f * kRes), 0, kRes - 1); };
  return (face * kRes + cell(u[(a + 1) % 3] * inv)) * kRes + cell(u[(a + 2) % 3] * inv);
}

namespace {

// Marks the cells of every direction from the light that can meet the box.
// Per face (axis a, sign): a box wholly behind the face's half-space is not
// seen through it; one in front projects (centrally, from the light) inside
// the bounding rectangle of its corners' projections (the image of a convex
// set is the hull of its corners' images); one that straddles the plane
// marks the whole face.
void MarkBox(const Eigen::Vector3f& lo_in, const Eigen::Vector3f& hi_in, LightCells* cells) {
  constexpr int R = LightCells::kRes;
  const Eigen::Vector3f lo = lo_in - Eigen::Vector3f::Constant(1e-3f), hi = hi_in + Eigen::Vector3f::Constant(1e-3f);
  for (int face = 0; face < 6; ++face) {
    const int a = face / 2, b = (a + 1) % 3, c = (a + 2) % 3;
    const float sign = face % 2 == 0 ? 1.0f : -1.0f;
    float dmin = kInf, dmax = -kInf, s0 = kInf, s1 = -kInf, t0 = kInf, t1 = -kInf;
    for (int k = 0; k < 8; ++k) {
      const Eigen::Vector3f p((k & 1) ? hi.x() : lo.x(), (k & 2) ? hi.y() : lo.y(), (k & 4) ? hi.z() : lo.z());
      const Eigen::Vector3f u = p - kKeyLight;
      const float d = sign * u[a];
      dmin = std::min(dmin, d);
      dmax = std::max(dmax, d);
      if (d > 0) {
        s0 = std::min(s0, u[b] / d);
        s1 = std::max(s1, u[b] / d);
        t0 = std::min(t0, u[c] / d);
        t1 = std::max(t1, u[c] / d);
      }
    }
    if (dmax <= 0) continue;
    int i0 = 0, i1 = R - 1, j0 = 0, j1 = R - 1;
    if (dmin > 1e-4f) {
      const auto cell = [](float f) { return std::clamp(static_cast<int>(std::floor((f + 1.0f) * 0.5f * R)), 0, R - 1); };
      i0 = cell(s0 - 2e-3f);
      i1 = cell(s1 + 2e-3f);
      j0 = cell(t0 - 2e-3f);
      j1 = cell(t1 + 2e-3f);
    }
    for (int i = i0; i <= i1; ++i)
      std::fill_n(cells->set.begin() + (face * R + i) * R + j0, j1 - j0 + 1, uint8_t{1});
  }
}

}  // namespace

FrameGeometry::~FrameGeometry() {
  if (scene) rtcReleaseScene(scene);
}

Renderer::Renderer(const Scene& scene, const std::vector<Camera>& cameras, const SimOptions& options)
    : scene_(scene), cameras_(cameras), options_(options) {
  // The actors' BVH is rebuilt for every instant (skinned, ~20k triangles):
  // Embree's Morton builder takes ~1.3 ms of one core for it where the default
  // (binned SAH) takes ~6 ms, i.e. 3 % instead of 15 % of a core at 25 fps,
  // and the traversal of the rendered views costs about the same (measured
  // with tests/bench/sim). Hits do not depend on the builder: the images are
  // bit-identical. No "threads=N": with oneTBB tasking Embree turns it into a
  // process-wide tbb::global_control, so threads=1 made every oneTBB loop of
  // a process that renders serial (EPVH and voxel carving in epvh_sim_bench
  // ran on one core). The simulated cameras' serve caps oneTBB itself while
  // it runs (ViewCache, gv_server.cc).
  device_ = rtcNewDevice("tri_builder=morton");
  const TriangleMesh& rest = scene.rest();
  indices_.reserve(rest.num_faces() * 3);
  for (const Triangle& f : rest.faces)
    for (int k = 0; k < 3; ++k) indices_.push_back(f[k].value);
  albedo_.reserve(rest.num_vertices() * 3);
  for (const Rgb8& c : rest.colors)
    for (int k = 0; k < 3; ++k) albedo_.push_back(c[k] / 255.0f);
  {
    face_group_.assign(rest.num_faces(), 0);
    num_groups_ = 1;
    const auto part = rest.int_attributes.find("part");
    if (part != rest.int_attributes.end() && part->second.size() == rest.num_vertices()) {
      std::map<int32_t, uint16_t> dense;
      for (size_t f = 0; f < rest.num_faces(); ++f) {
        const auto it = dense.emplace(part->second[rest.faces[f][0].value], static_cast<uint16_t>(dense.size())).first;
        face_group_[f] = it->second;
      }
      num_groups_ = std::max<int>(1, static_cast<int>(dense.size()));
    }
  }
  for (const Camera& cam : cameras_) {
    auto d = std::make_unique<CameraData>();
    d->centre = cam.Center().cast<float>();
    d->world_from_cam = cam.cam_from_world.rotation.transpose().cast<float>();
    d->fx = static_cast<float>(cam.K(0, 0));
    d->fy = static_cast<float>(cam.K(1, 1));
    d->cx = static_cast<float>(cam.K(0, 2));
    d->cy = static_cast<float>(cam.K(1, 2));
    d->skew = static_cast<float>(cam.K(0, 1));
    if (!cam.distortion.IsZero()) {
      d->rays.resize(static_cast<size_t>(cam.width) * cam.height * 2);
      tbb::parallel_for(0, cam.height, [&](int y) {
        for (int x = 0; x < cam.width; ++x) {
          const Eigen::Vector2d u = cam.UndistortPixel(Eigen::Vector2d(x, y));
          const double yn = (u.y() - cam.K(1, 2)) / cam.K(1, 1);
          const double xn = (u.x() - cam.K(0, 2) - cam.K(0, 1) * yn) / cam.K(0, 0);
          d->rays[(static_cast<size_t>(y) * cam.width + x) * 2] = static_cast<float>(xn);
          d->rays[(static_cast<size_t>(y) * cam.width + x) * 2 + 1] = static_cast<float>(yn);
        }
      });
    }
    camera_data_.push_back(std::move(d));
  }
  size_t pixels = 0;
  for (const Camera& cam : cameras_) pixels += static_cast<size_t>(cam.width) * cam.height;
  if (pixels <= kStageCachePixels) {
    for (size_t c = 0; c < cameras_.size(); ++c) {
      const Camera& cam = cameras_[c];
      CameraData& d = *camera_data_[c];
      d.stage.resize(static_cast<size_t>(cam.width) * cam.height * 4);
      d.material.resize(static_cast<size_t>(cam.width) * cam.height);
      d.light_cell.resize(static_cast<size_t>(cam.width) * cam.height);
      d.stage_light.assign(static_cast<size_t>(cam.width) * cam.height, kAmbient);
      tbb::parallel_for(0, cam.height, [&](int y) {
        for (int x = 0; x < cam.width; ++x) {
          const size_t i = static_cast<size_t>(y) * cam.width + x;
          float xn, yn;
          if (!d.rays.empty()) {
            xn = d.rays[2 * i];
            yn = d.rays[2 * i + 1];
          } else {
            yn = (y - d.cy) / d.fy;
            xn = (x - d.cx - d.skew * yn) / d.fx;
          }
          const Eigen::Vector3f dir = d.world_from_cam * Eigen::Vector3f(xn, yn, 1.0f);
          float t;
          Eigen::Vector3f n = Eigen::Vector3f::UnitZ(), a = kOutsideAlbedo;  // StageHit sets them
          StageHit(d.centre, dir, &t, &n, &a);
          d.material[i] = a == kFloorAlbedo ? 0 : (a == kBackdropAlbedo ? 1 : 2);
          if (t == kInf) {
            d.stage[4 * i + 3] = -1;
            continue;
          }
          const Eigen::Vector3f p = d.centre + t * dir;
          const Eigen::Vector3f so = p + 1e-3f * n;
          d.stage[4 * i] = so.x();
          d.stage[4 * i + 1] = so.y();
          d.stage[4 * i + 2] = so.z();
          d.stage[4 * i + 3] = std::max(0.0f, n.dot((kKeyLight - p).normalized()));
          d.light_cell[i] = static_cast<uint16_t>(LightCells::CellOf(so - kKeyLight));
          // The light of a lit, unoccluded stage point, as the shading pass computes it (vis = 1).
          if (d.stage[4 * i + 3] > 0) d.stage_light[i] += kKey * 1.0f * d.stage[4 * i + 3];
        }
      });
      const int tw = (cam.width + kTile - 1) / kTile, th = (cam.height + kTile - 1) / kTile;
      d.tile_cells.assign(static_cast<size_t>(tw) * th, {});
      d.tile_cell_count.assign(static_cast<size_t>(tw) * th, 0);
      for (int ty = 0; ty < th; ++ty)
        for (int tx = 0; tx < tw; ++tx) {
          const size_t t = static_cast<size_t>(ty) * tw + tx;
          auto& cells = d.tile_cells[t];
          uint8_t& count = d.tile_cell_count[t];
          for (int y = ty * kTile; y < std::min(cam.height, ty * kTile + kTile); ++y)
            for (int x = tx * kTile; x < std::min(cam.width, tx * kTile + kTile); ++x) {
              const size_t i = static_cast<size_t>(y) * cam.width + x;
              if (!(d.stage[4 * i + 3] > 0) || count > CameraData::kTileCells) continue;
              if (std::find(cells.begin(), cells.begin() + std::min<int>(count, CameraData::kTileCells), d.light_cell[i]) !=
                  cells.begin() + std::min<int>(count, CameraData::kTileCells))
                continue;
              if (count < CameraData::kTileCells) cells[count] = d.light_cell[i];
              ++count;
            }
        }
    }
  }
}

Renderer::~Renderer() {
  camera_data_.clear();
  if (device_) rtcReleaseDevice(device_);
}

std::shared_ptr<const FrameGeometry> Renderer::Build(int64_t index, PosedScene posed) const {
  auto frame = std::make_shared<FrameGeometry>();
  frame->index = index;
  const size_t nv = posed.positions.size();
  const size_t nf = indices_.size() / 3;
  // Area-weighted vertex normals of the posed mesh (smooth shading).
  std::vector<Eigen::Vector3d> n(nv, Eigen::Vector3d::Zero());
  for (size_t f = 0; f < nf; ++f) {
    const uint32_t a = indices_[3 * f], b = indices_[3 * f + 1], c = indices_[3 * f + 2];
    const Eigen::Vector3d fn = (posed.positions[b] - posed.positions[a]).cross(posed.positions[c] - posed.positions[a]);
    n[a] += fn;
    n[b] += fn;
    n[c] += fn;
  }
  frame->normals.resize(nv * 3);
  frame->lo = Eigen::Vector3f::Constant(kInf);
  frame->hi = Eigen::Vector3f::Constant(-kInf);
  RTCScene rs = rtcNewScene(device_);
  rtcSetSceneBuildQuality(rs, RTC_BUILD_QUALITY_LOW);
  RTCGeometry geom = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* vb = static_cast<float*>(
      rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), nv));
  auto* ib = static_cast<uint32_t*>(
      rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(uint32_t), nf));
  for (size_t v = 0; v < nv; ++v) {
    const Eigen::Vector3f p = posed.positions[v].cast<float>();
    vb[3 * v] = p.x();
    vb[3 * v + 1] = p.y();
    vb[3 * v + 2] = p.z();
    frame->lo = frame->lo.cwiseMin(p);
    frame->hi = frame->hi.cwiseMax(p);
    const double len = n[v].norm();
    const Eigen::Vector3d u = len > 0 ? Eigen::Vector3d(n[v] / len) : Eigen::Vector3d(0, 0, 1);
    for (int k = 0; k < 3; ++k) frame->normals[3 * v + k] = static_cast<float>(u[k]);
  }
  std::copy(indices_.begin(), indices_.end(), ib);
  frame->group_lo.assign(num_groups_, Eigen::Vector3f::Constant(kInf));
  frame->group_hi.assign(num_groups_, Eigen::Vector3f::Constant(-kInf));
  for (size_t f = 0; f < nf; ++f) {
    Eigen::Vector3f& glo = frame->group_lo[face_group_[f]];
    Eigen::Vector3f& ghi = frame->group_hi[face_group_[f]];
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3f p(vb[3 * ib[3 * f + k]], vb[3 * ib[3 * f + k] + 1], vb[3 * ib[3 * f + k] + 2]);
      glo = glo.cwiseMin(p);
      ghi = ghi.cwiseMax(p);
    }
  }
  for (int g = 0; g < num_groups_; ++g) {
    if (frame->group_lo[g].x() <= frame->group_hi[g].x()) MarkBox(frame->group_lo[g], frame->group_hi[g], &frame->light_cells);
  }
  rtcCommitGeometry(geom);
  rtcAttachGeometry(rs, geom);
  rtcReleaseGeometry(geom);
  rtcCommitScene(rs);
  frame->scene = rs;
  frame->posed = std::move(posed);
  return frame;
}

void Renderer::ScreenRect(const Eigen::Vector3f& lo_f, const Eigen::Vector3f& hi_f, int camera, int rect[4]) const {
  const Camera& cam = cameras_[camera];
  rect[0] = 0;
  rect[1] = 0;
  rect[2] = cam.width;
  rect[3] = cam.height;
  if (!(lo_f.x() <= hi_f.x())) {  // nothing to hit
    rect[2] = rect[3] = 0;
    return;
  }
  const Eigen::Vector3d lo = lo_f.cast<double>() - Eigen::Vector3d::Constant(0.01);
  const Eigen::Vector3d hi = hi_f.cast<double>() + Eigen::Vector3d::Constant(0.01);
  // Pinhole: the box's projection lies inside its corners' bounding rectangle.
  // With distortion, sample the box surface densely and add a margin.
  const int steps = cam.distortion.IsZero() ? 1 : 6;
  double x0 = 1e30, y0 = 1e30, x1 = -1e30, y1 = -1e30;
  for (int i = 0; i <= steps; ++i)
    for (int j = 0; j <= steps; ++j)
      for (int k = 0; k <= steps; ++k) {
        if (steps > 1 && i != 0 && i != steps && j != 0 && j != steps && k != 0 && k != steps) continue;
        const Eigen::Vector3d p(lo.x() + (hi.x() - lo.x()) * i / steps, lo.y() + (hi.y() - lo.y()) * j / steps,
                                lo.z() + (hi.z() - lo.z()) * k / steps);
        const Eigen::Vector3d q = cam.cam_from_world * p;
        if (q.z() < 0.02) return;  // box reaches behind the camera: test every pixel
        const auto px = cam.distortion.IsZero() ? cam.ProjectPinhole(p) : cam.Project(p);
        if (!px) return;
        x0 = std::min(x0, px->x());
        y0 = std::min(y0, px->y());
        x1 = std::max(x1, px->x());
        y1 = std::max(y1, px->y());
      }
  const double margin = steps > 1 ? 4.0 : 1.0;
  rect[0] = std::max(0, static_cast<int>(std::floor(x0 - margin)));
  rect[1] = std::max(0, static_cast<int>(std::floor(y0 - margin)));
  rect[2] = std::min(cam.width, static_cast<int>(std::ceil(x1 + margin)) + 1);
  rect[3] = std::min(cam.height, static_cast<int>(std::ceil(y1 + margin)) + 1);
}

void Renderer::TileMask(const FrameGeometry& frame, int camera, std::vector<uint8_t>* tiles) const {
  const Camera& cam = cameras_[camera];
  const int tw = (cam.width + kTile - 1) / kTile, th = (cam.height + kTile - 1) / kTile;
  tiles->assign(static_cast<size_t>(tw) * th, 0);
  for (size_t g = 0; g < frame.group_lo.size(); ++g) {
    int rect[4];
    ScreenRect(frame.group_lo[g], frame.group_hi[g], camera, rect);
    if (rect[2] <= rect[0] || rect[3] <= rect[1]) continue;
    // Tile i covers pixels [4i, 4i + 4): it meets [r0, r2) for floor(r0/4) <= i < ceil(r2/4).
    for (int ty = rect[1] / kTile; ty < (rect[3] + kTile - 1) / kTile; ++ty)
      std::fill_n(tiles->begin() + static_cast<size_t>(ty) * tw + rect[0] / kTile,
                  (rect[2] + kTile - 1) / kTile - rect[0] / kTile, uint8_t{1});
  }
}


namespace {

// A 4×4 tile of the precomputed stage that no primary ray through it can hit
// an actor in (the caller checked the screen rectangles): when none of its lit
// pixels' shadow rays can meet an actor either (its light cell is clear), the
// tile is the lit stage, which the band buffers already hold (stage_light,
// material), so it needs no rays and no per-pixel work before the exposure.
inline bool StageTileMayBeShadowedScan(const float* stage, const uint16_t* light_cell, const uint8_t* light_set, int w,
                                       int tx, int ty, int y1) {
  const int x1 = std::min(w, tx + kTile), yy1 = std::min(y1, ty + kTile);
  for (int y = ty; y < yy1; ++y) {
    for (int x = tx; x < x1; ++x) {
      const size_t i = static_cast<size_t>(y) * w + x;
      if (stage[4 * i + 3] > 0 && light_set[light_cell[i]]) return true;
    }
  }
  return false;
}

inline uint8_t StageMaterial(const Eigen::Vector3f& albedo) {
  return albedo == kFloorAlbedo ? 0 : (albedo == kBackdropAlbedo ? 1 : 2);
}

}  // namespace

bool Renderer::StageTileMayBeShadowed(const CameraData& cd, const uint8_t* light_set, int w, int tx, int ty, int y1) {
  const size_t t = static_cast<size_t>(ty / kTile) * ((w + kTile - 1) / kTile) + tx / kTile;
  const int count = cd.tile_cell_count[t];
  if (count > CameraData::kTileCells || ty + kTile > y1)  // many cells, or a band cut short: every pixel
    return StageTileMayBeShadowedScan(cd.stage.data(), cd.light_cell.data(), light_set, w, tx, ty, y1);
  for (int k = 0; k < count; ++k)
    if (light_set[cd.tile_cells[t][k]]) return true;
  return false;
}

// Per band of 4 rows: the geometric pass leaves each pixel's light (ambient +
// key light with its shadow) and albedo (a stage material, or an actor's
// interpolated colour) in band buffers — the precomputed stage as it is, rays
// only where an actor or its shadow may be — and ExposeRow turns them into
// RGB with exposure and noise for whole rows at once (16 pixels per step with
// AVX-512). The bytes are those of the per-pixel code this replaced (the 1620
// view hashes of tests/bench/sim/sim_view_bench --hashes over three motions,
// six option sets and two resolutions; RenderTest.ExposeBuildsAgree).
void Renderer::RenderRows(const FrameGeometry& frame, int camera, bool shade, int y0, int y1,
                          const std::vector<uint8_t>& tiles, RenderedView* out) const {
  const Camera& cam = cameras_[camera];
  const CameraData& cd = *camera_data_[camera];
  const int w = cam.width;
  const bool distorted = !cd.rays.empty();
  const float gain = static_cast<float>(std::pow(10.0, options_.gain_db / 20.0));
  uint64_t frame_key = SplitMix(options_.seed * 0x2545F4914F6CDD1Dull + static_cast<uint64_t>(frame.index));
  const float flicker =
      1.0f + static_cast<float>(options_.flicker) * ((SplitMix(frame_key ^ 0xF11C) >> 11) * (2.0f / 9007199254740992.0f) - 1.0f);
  const float exposure = static_cast<float>(options_.exposure_us / 10000.0) * gain * flicker * 255.0f;
  const float sigma = static_cast<float>(options_.noise_sigma) * gain;
  const float shadow_keep = 1.0f - static_cast<float>(options_.shadow_strength);
  const uint64_t cam_key = SplitMix(frame_key + 0x51ED27ull * static_cast<uint64_t>(camera + 1));
  const float* vn = frame.normals.data();

  alignas(64) RTCRayHit16 rh;
  alignas(64) RTCRay16 sr;
  alignas(64) int valid[16];
  alignas(64) int svalid[16];
  float key_factor[16];
  bool lit_side[16];
  const bool cached = !cd.stage.empty();
  const Eigen::Vector3f sphere_c = 0.5f * (frame.lo + frame.hi);
  const float sphere_r2 = 0.25f * (frame.hi - frame.lo).squaredNorm() + 1e-4f;
  RTCIntersectContext ctx;

  // Band buffers (kTile rows × w), ExposeRowArgs.
  // Kept per thread (no allocation per call: RenderView's parallel loop calls
  // this once per 8 rows).
  const size_t band = shade ? static_cast<size_t>(kTile) * w : 0;
  thread_local std::vector<float> light, albedo_r, albedo_g, albedo_b;
  thread_local std::vector<uint8_t> material;
  for (auto* v : {&light, &albedo_r, &albedo_g, &albedo_b})
    if (v->size() < band) v->resize(band);
  if (material.size() < band) material.resize(band);
  float stage_albedo[3 * kExplicitAlbedo];
  for (int m = 0; m < kExplicitAlbedo; ++m)
    for (int c = 0; c < 3; ++c) stage_albedo[3 * m + c] = kAlbedo[m][c];

  const int tw = (w + kTile - 1) / kTile;
  const uint8_t* light_set = frame.light_cells.set.data();
  for (int ty = y0; ty < y1; ty += kTile) {
    const int rows = std::min(kTile, y1 - ty);
    for (int j = 0; j < rows; ++j) {
      std::fill_n(out->mask.ptr<uint8_t>(ty + j), w, uint8_t{0});
      if (shade && cached) {
        const size_t row = static_cast<size_t>(ty + j) * w;
        std::copy_n(cd.stage_light.data() + row, w, light.data() + static_cast<size_t>(j) * w);
        std::copy_n(cd.material.data() + row, w, material.data() + static_cast<size_t>(j) * w);
      }
    }
    for (int tx = 0; tx < w; tx += kTile) {
      const bool in_rect = tiles[static_cast<size_t>(ty / kTile) * tw + tx / kTile] != 0;
      if (!in_rect && (!shade || (cached && !StageTileMayBeShadowed(cd, light_set, w, tx, ty, y1))))
        continue;  // mask 0; shaded: the lit stage already in the band buffers
      bool any_primary = false;
      // Outside the actors' screen rectangle with the stage precomputed, a
      // pixel needs no primary ray at all.
      const bool need_rays = in_rect || !cached;
      for (int l = 0; l < 16; ++l) {
        const int x = tx + (l & 3), y = ty + (l >> 2);
        const bool inside = x < w && y < y1;
        if (!need_rays) {
          rh.hit.geomID[l] = RTC_INVALID_GEOMETRY_ID;
          continue;
        }
        float xn = 0, yn = 0;
        if (inside) {
          if (distorted) {
            xn = cd.rays[(static_cast<size_t>(y) * w + x) * 2];
            yn = cd.rays[(static_cast<size_t>(y) * w + x) * 2 + 1];
          } else {
            yn = (y - cd.cy) / cd.fy;
            xn = (x - cd.cx - cd.skew * yn) / cd.fx;
          }
        }
        const Eigen::Vector3f d = cd.world_from_cam * Eigen::Vector3f(xn, yn, 1.0f);
        rh.ray.org_x[l] = cd.centre.x();
        rh.ray.org_y[l] = cd.centre.y();
        rh.ray.org_z[l] = cd.centre.z();
        rh.ray.dir_x[l] = d.x();
        rh.ray.dir_y[l] = d.y();
        rh.ray.dir_z[l] = d.z();
        rh.ray.tnear[l] = 0.0f;
        rh.ray.tfar[l] = kInf;
        rh.ray.mask[l] = 0xFFFFFFFFu;
        rh.ray.time[l] = 0.0f;
        rh.ray.flags[l] = 0;
        rh.ray.id[l] = l;
        rh.hit.geomID[l] = RTC_INVALID_GEOMETRY_ID;
        rh.hit.instID[0][l] = RTC_INVALID_GEOMETRY_ID;
        valid[l] = inside && in_rect ? -1 : 0;
        any_primary |= valid[l] != 0;
      }
      if (any_primary) {
        rtcInitIntersectContext(&ctx);
        ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
        rtcIntersect16(valid, frame.scene, &ctx, &rh);
      }
      // Mask.
      for (int l = 0; l < 16; ++l) {
        const int x = tx + (l & 3), y = ty + (l >> 2);
        if (x >= w || y >= y1) continue;
        if (rh.hit.geomID[l] != RTC_INVALID_GEOMETRY_ID) out->mask.ptr<uint8_t>(y)[x] = 255;
      }
      if (!shade) continue;
      // Surface points, normals (facing the camera) and albedo; shadow rays for
      // lit points whose segment to the light can reach the actors.
      bool any_shadow = false;
      for (int l = 0; l < 16; ++l) {
        const int x = tx + (l & 3), y = ty + (l >> 2);
        svalid[l] = 0;
        lit_side[l] = false;
        key_factor[l] = 0;
        if (x >= w || y >= y1) continue;
        const size_t b = static_cast<size_t>(y - ty) * w + x;  // band buffer index
        const Eigen::Vector3f o(rh.ray.org_x[l], rh.ray.org_y[l], rh.ray.org_z[l]);
        const Eigen::Vector3f d(rh.ray.dir_x[l], rh.ray.dir_y[l], rh.ray.dir_z[l]);
        const bool actor = rh.hit.geomID[l] != RTC_INVALID_GEOMETRY_ID;
        Eigen::Vector3f so;
        if (actor) {
          const float t = rh.ray.tfar[l];
          const uint32_t f = rh.hit.primID[l];
          const uint32_t a = indices_[3 * f], bb = indices_[3 * f + 1], c = indices_[3 * f + 2];
          const float u = rh.hit.u[l], v = rh.hit.v[l], s = 1.0f - u - v;
          Eigen::Vector3f nrm(s * vn[3 * a] + u * vn[3 * bb] + v * vn[3 * c],
                              s * vn[3 * a + 1] + u * vn[3 * bb + 1] + v * vn[3 * c + 1],
                              s * vn[3 * a + 2] + u * vn[3 * bb + 2] + v * vn[3 * c + 2]);
          if (nrm.dot(d) > 0) nrm = -nrm;
          nrm.normalize();
          material[b] = kExplicitAlbedo;
          albedo_r[b] = s * albedo_[3 * a] + u * albedo_[3 * bb] + v * albedo_[3 * c];
          albedo_g[b] = s * albedo_[3 * a + 1] + u * albedo_[3 * bb + 1] + v * albedo_[3 * c + 1];
          albedo_b[b] = s * albedo_[3 * a + 2] + u * albedo_[3 * bb + 2] + v * albedo_[3 * c + 2];
          const Eigen::Vector3f p = o + t * d;
          const Eigen::Vector3f to_light = kKeyLight - p;
          const float nl = nrm.dot(to_light);
          if (nl <= 0) continue;
          key_factor[l] = nl / to_light.norm();
          so = p + 1e-3f * nrm;
        } else if (cached) {
          const float* st = &cd.stage[4 * (static_cast<size_t>(y) * w + x)];  // material[b]: the band copy
          if (st[3] <= 0) continue;
          key_factor[l] = st[3];
          so = Eigen::Vector3f(st[0], st[1], st[2]);
        } else {
          float t;
          Eigen::Vector3f nrm, albedo;
          StageHit(o, d, &t, &nrm, &albedo);
          material[b] = StageMaterial(albedo);
          if (t == kInf) continue;
          const Eigen::Vector3f p = o + t * d;
          const Eigen::Vector3f to_light = kKeyLight - p;
          const float nl = nrm.dot(to_light);
          if (nl <= 0) continue;
          key_factor[l] = nl / to_light.norm();
          so = p + 1e-3f * nrm;
        }
        lit_side[l] = true;
        const Eigen::Vector3f sd = kKeyLight - so;
        if (!actor) {
          // Cheapest reject first: no part's box lies in this direction from the light.
          const int cell = cached ? cd.light_cell[static_cast<size_t>(y) * w + x] : LightCells::CellOf(so - kKeyLight);
          if (!light_set[cell]) continue;
          // Then: the segment so → light misses the actors' bounding sphere.
          const Eigen::Vector3f wc = sphere_c - so;
          const float along = std::clamp(wc.dot(sd) / sd.squaredNorm(), 0.0f, 1.0f);
          if ((wc - along * sd).squaredNorm() > sphere_r2) continue;
          if (!RayHitsBox(so, sd, 1.0f, frame.lo, frame.hi)) continue;
        }
        sr.org_x[l] = so.x();
        sr.org_y[l] = so.y();
        sr.org_z[l] = so.z();
        sr.dir_x[l] = sd.x();
        sr.dir_y[l] = sd.y();
        sr.dir_z[l] = sd.z();
        sr.tnear[l] = 0.0f;
        sr.tfar[l] = 1.0f;  // the light is at t = 1
        sr.mask[l] = 0xFFFFFFFFu;
        sr.time[l] = 0.0f;
        sr.flags[l] = 0;
        sr.id[l] = l;
        svalid[l] = -1;
        any_shadow = true;
      }
      if (any_shadow) {
        rtcInitIntersectContext(&ctx);
        rtcOccluded16(svalid, frame.scene, &ctx, &sr);
      }
      for (int l = 0; l < 16; ++l) {
        const int x = tx + (l & 3), y = ty + (l >> 2);
        if (x >= w || y >= y1) continue;
        float lt = kAmbient;
        if (lit_side[l]) {
          const float vis = (svalid[l] && sr.tfar[l] < 0) ? shadow_keep : 1.0f;
          lt += kKey * vis * key_factor[l];
        }
        light[static_cast<size_t>(y - ty) * w + x] = lt;
      }
    }
    if (!shade) continue;
    for (int j = 0; j < rows; ++j) {
      const size_t o = static_cast<size_t>(j) * w;
      ExposeRowArgs row;
      row.x0 = 0;
      row.n = w;
      row.y = ty + j;
      row.light = light.data() + o;
      row.material = material.data() + o;
      row.r = albedo_r.data() + o;
      row.g = albedo_g.data() + o;
      row.b = albedo_b.data() + o;
      row.stage_albedo = stage_albedo;
      row.cam_key = cam_key;
      row.exposure = exposure;
      row.sigma = sigma;
      row.gauss = GaussTable();
      row.rgb = out->rgb.ptr<uint8_t>(ty + j);
      ExposeRow(row);
    }
  }
}
void Renderer::RenderView(const FrameGeometry& frame, int camera, bool shade, RenderedView* out, bool parallel) const {
  const Camera& cam = cameras_[camera];
  if (out->mask.rows != cam.height || out->mask.cols != cam.width || out->mask.type() != CV_8UC1)
    out->mask.create(cam.height, cam.width, CV_8UC1);
  if (shade && (out->rgb.rows != cam.height || out->rgb.cols != cam.width || out->rgb.type() != CV_8UC3))
    out->rgb.create(cam.height, cam.width, CV_8UC3);
  std::vector<uint8_t> tiles;
  TileMask(frame, camera, &tiles);
  if (!parallel) {
    RenderRows(frame, camera, shade, 0, cam.height, tiles, out);
    return;
  }
  const int blocks = (cam.height + 2 * kTile - 1) / (2 * kTile);
  tbb::parallel_for(0, blocks, [&](int b) {
    const int y0 = b * 2 * kTile;
    RenderRows(frame, camera, shade, y0, std::min(cam.height, y0 + 2 * kTile), tiles, out);
  });
}

void Renderer::RenderAll(const FrameGeometry& frame, bool shade, std::vector<RenderedView>* out) const {
  const int n = static_cast<int>(cameras_.size());
  out->resize(n);
  std::vector<std::vector<uint8_t>> tiles(n);
  int max_h = 0;
  for (int c = 0; c < n; ++c) {
    const Camera& cam = cameras_[c];
    RenderedView& v = (*out)[c];
    if (v.mask.rows != cam.height || v.mask.cols != cam.width || v.mask.type() != CV_8UC1)
      v.mask.create(cam.height, cam.width, CV_8UC1);
    if (shade && (v.rgb.rows != cam.height || v.rgb.cols != cam.width || v.rgb.type() != CV_8UC3))
      v.rgb.create(cam.height, cam.width, CV_8UC3);
    TileMask(frame, c, &tiles[c]);
    max_h = std::max(max_h, cam.height);
  }
  const int blocks = (max_h + 2 * kTile - 1) / (2 * kTile);
  tbb::parallel_for(0, n * blocks, [&](int job) {
    const int c = job / blocks, y0 = (job % blocks) * 2 * kTile;
    const int h = cameras_[c].height;
    if (y0 >= h) return;
    RenderRows(frame, c, shade, y0, std::min(h, y0 + 2 * kTile), tiles[c], &(*out)[c]);
  });
}

void Renderer::RenderViewSingleRay(const FrameGeometry& frame, int camera, RenderedView* out) const {
  const Camera& cam = cameras_[camera];
  const CameraData& cd = *camera_data_[camera];
  out->mask.create(cam.height, cam.width, CV_8UC1);
  out->rgb.create(cam.height, cam.width, CV_8UC3);
  const float* vn = frame.normals.data();
  const float shadow_keep = 1.0f - static_cast<float>(options_.shadow_strength);
  const float exposure = static_cast<float>(options_.exposure_us / 10000.0 * std::pow(10.0, options_.gain_db / 20.0)) * 255.0f;
  RTCIntersectContext ctx;
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) {
      float xn, yn;
      if (!cd.rays.empty()) {
        xn = cd.rays[(static_cast<size_t>(y) * cam.width + x) * 2];
        yn = cd.rays[(static_cast<size_t>(y) * cam.width + x) * 2 + 1];
      } else {
        yn = (y - cd.cy) / cd.fy;
        xn = (x - cd.cx - cd.skew * yn) / cd.fx;
      }
      const Eigen::Vector3f d = cd.world_from_cam * Eigen::Vector3f(xn, yn, 1.0f);
      RTCRayHit rh{};
      rh.ray.org_x = cd.centre.x();
      rh.ray.org_y = cd.centre.y();
      rh.ray.org_z = cd.centre.z();
      rh.ray.dir_x = d.x();
      rh.ray.dir_y = d.y();
      rh.ray.dir_z = d.z();
      rh.ray.tnear = 0;
      rh.ray.tfar = kInf;
      rh.ray.mask = 0xFFFFFFFFu;
      rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
      rtcInitIntersectContext(&ctx);
      rtcIntersect1(frame.scene, &ctx, &rh);
      const bool actor = rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
      out->mask.ptr<uint8_t>(y)[x] = actor ? 255 : 0;
      Eigen::Vector3f n, a;
      float t;
      if (actor) {
        t = rh.ray.tfar;
        const uint32_t f = rh.hit.primID;
        const uint32_t i0 = indices_[3 * f], i1 = indices_[3 * f + 1], i2 = indices_[3 * f + 2];
        const float u = rh.hit.u, v = rh.hit.v, s = 1 - u - v;
        n = Eigen::Vector3f(s * vn[3 * i0] + u * vn[3 * i1] + v * vn[3 * i2],
                            s * vn[3 * i0 + 1] + u * vn[3 * i1 + 1] + v * vn[3 * i2 + 1],
                            s * vn[3 * i0 + 2] + u * vn[3 * i1 + 2] + v * vn[3 * i2 + 2]);
        if (n.dot(d) > 0) n = -n;
        n.normalize();
        a = Eigen::Vector3f(s * albedo_[3 * i0] + u * albedo_[3 * i1] + v * albedo_[3 * i2],
                            s * albedo_[3 * i0 + 1] + u * albedo_[3 * i1 + 1] + v * albedo_[3 * i2 + 1],
                            s * albedo_[3 * i0 + 2] + u * albedo_[3 * i1 + 2] + v * albedo_[3 * i2 + 2]);
      } else {
        StageHit(cd.centre, d, &t, &n, &a);
      }
      float light = kAmbient;
      if (t != kInf) {
        const Eigen::Vector3f p = cd.centre + t * d;
        if (n.dot(kKeyLight - p) > 0) {
          RTCRay sr{};
          const Eigen::Vector3f so = p + 1e-3f * n, sd = kKeyLight - so;
          sr.org_x = so.x();
          sr.org_y = so.y();
          sr.org_z = so.z();
          sr.dir_x = sd.x();
          sr.dir_y = sd.y();
          sr.dir_z = sd.z();
          sr.tnear = 0;
          sr.tfar = 1;
          sr.mask = 0xFFFFFFFFu;
          rtcInitIntersectContext(&ctx);
          rtcOccluded1(frame.scene, &ctx, &sr);
          const float vis = sr.tfar < 0 ? shadow_keep : 1.0f;
          light += kKey * vis * std::max(0.0f, n.dot((kKeyLight - p).normalized()));
        }
      }
      uint8_t* px = out->rgb.ptr<uint8_t>(y) + 3 * x;
      for (int c = 0; c < 3; ++c) px[c] = static_cast<uint8_t>(std::clamp(a[c] * light * exposure + 0.5f, 0.0f, 255.0f));
    }
}

}  // namespace hullcast::sim
