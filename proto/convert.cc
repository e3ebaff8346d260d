#include "proto/convert.h"

#include <algorithm>

#include "proto/draco_codec.h"

namespace hullcast::proto {
namespace {

void RingToProto(const Ring& ring, v1::Ring* out) {
  auto* xy = out->mutable_xy();
  xy->Clear();
  xy->Reserve(static_cast<int>(2 * ring.size()));
  for (const Eigen::Vector2d& p : ring) {
    xy->AddAlreadyReserved(static_cast<float>(p.x()));
    xy->AddAlreadyReserved(static_cast<float>(p.y()));
  }
}

// The ring was validated (even count >= 6, finite).
Ring RingFromProto(const v1::Ring& m) {
  Ring ring;
  ring.reserve(m.xy_size() / 2);
  for (int i = 0; i + 1 < m.xy_size(); i += 2) ring.emplace_back(m.xy(i), m.xy(i + 1));
  return ring;
}

}  // namespace

void RigidToProto(const Rigid3d& rigid, v1::Rigid3* out) {
  out->clear_rotation();
  out->clear_translation();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out->add_rotation(rigid.rotation(r, c));
  }
  for (int i = 0; i < 3; ++i) out->add_translation(rigid.translation(i));
}

Result<Rigid3d> RigidFromProto(const v1::Rigid3& m) {
  HC_RETURN_IF_ERROR(ValidateRigid(m));
  Rigid3d rigid;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) rigid.rotation(r, c) = m.rotation(3 * r + c);
  }
  for (int i = 0; i < 3; ++i) rigid.translation(i) = m.translation(i);
  return rigid;
}

v1::CameraInfo ToCameraInfo(const Camera& camera, const CameraIdentity& identity) {
  v1::CameraInfo info;
  info.set_schema_version(kSchemaVersion);
  info.set_id(identity.id);
  info.set_index(identity.index.valid() ? identity.index.value : 0);
  info.set_width(static_cast<uint32_t>(std::max(camera.width, 0)));
  info.set_height(static_cast<uint32_t>(std::max(camera.height, 0)));
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) info.add_k(camera.K(r, c));
  }
  const auto& d = camera.distortion.coeffs;
  const bool rational = d[5] != 0 || d[6] != 0 || d[7] != 0;
  const bool any = rational || std::any_of(d.begin(), d.begin() + 5, [](double v) { return v != 0; });
  const int count = rational ? 8 : (any ? 5 : 0);
  for (int i = 0; i < count; ++i) info.add_distortion(d[i]);
  RigidToProto(camera.cam_from_world, info.mutable_cam_from_world());
  info.set_serial(identity.serial);
  info.set_host(identity.host);
  return info;
}

Result<Camera> CameraFromInfo(const v1::CameraInfo& info) {
  HC_RETURN_IF_ERROR(CheckSchemaVersion(info));
  HC_RETURN_IF_ERROR(ValidateCameraGeometry(info));
  Camera camera;
  camera.width = static_cast<int>(info.width());
  camera.height = static_cast<int>(info.height());
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) camera.K(r, c) = info.k(3 * r + c);
  }
  camera.distortion.coeffs.fill(0.0);
  for (int i = 0; i < info.distortion_size(); ++i) camera.distortion.coeffs[i] = info.distortion(i);
  HC_ASSIGN_OR_RETURN(camera.cam_from_world, RigidFromProto(info.cam_from_world()));
  return camera;
}

CameraIdentity IdentityFromInfo(const v1::CameraInfo& info) {
  return {info.id(), CameraIndex(info.index()), info.serial(), info.host()};
}

Result<std::vector<Camera>> CamerasFromCalibration(const v1::Calibration& calibration) {
  HC_RETURN_IF_ERROR(Validate(calibration));
  std::vector<Camera> cameras(calibration.cameras_size());
  for (const auto& info : calibration.cameras()) {
    HC_ASSIGN_OR_RETURN(cameras[info.index()], CameraFromInfo(info));
  }
  return cameras;
}

void SilhouetteToProto(const Silhouette& silhouette, v1::SilhouetteFrame* frame) {
  frame->clear_polygons();
  frame->mutable_polygons()->Reserve(static_cast<int>(silhouette.size()));
  for (const PolygonWithHoles& polygon : silhouette) {
    v1::Polygon* out = frame->add_polygons();
    RingToProto(polygon.outer, out->mutable_outer());
    for (const Ring& hole : polygon.holes) RingToProto(hole, out->add_holes());
  }
}

Result<Silhouette> SilhouetteFromProto(const v1::SilhouetteFrame& frame) {
  HC_RETURN_IF_ERROR(Validate(frame));
  Silhouette silhouette;
  silhouette.reserve(frame.polygons_size());
  for (const v1::Polygon& m : frame.polygons()) {
    PolygonWithHoles polygon;
    polygon.outer = RingFromProto(m.outer());
    polygon.holes.reserve(m.holes_size());
    for (const v1::Ring& hole : m.holes()) polygon.holes.push_back(RingFromProto(hole));
    polygon.Orient();
    silhouette.push_back(std::move(polygon));
  }
  return silhouette;
}

void MeshToProto(const TriangleMesh& mesh, v1::MeshFrame* frame) {
  frame->set_encoding(v1::GEOMETRY_ENCODING_RAW);
  frame->clear_draco();
  auto* vertices = frame->mutable_vertices();
  vertices->Resize(static_cast<int>(3 * mesh.positions.size()), 0.0f);
  float* v = vertices->mutable_data();
  for (const Eigen::Vector3d& p : mesh.positions) {
    *v++ = static_cast<float>(p.x());
    *v++ = static_cast<float>(p.y());
    *v++ = static_cast<float>(p.z());
  }
  auto* faces = frame->mutable_faces();
  faces->Resize(static_cast<int>(3 * mesh.faces.size()), 0u);
  uint32_t* f = faces->mutable_data();
  for (const Triangle& t : mesh.faces) {
    *f++ = t[0].value;
    *f++ = t[1].value;
    *f++ = t[2].value;
  }
  std::string* colors = frame->mutable_colors();
  colors->clear();
  // Colours only when there is one per vertex; a partial array would make
  // the message invalid for every reader.
  if (mesh.colors.size() == mesh.positions.size() && !mesh.colors.empty()) {
    colors->resize(3 * mesh.colors.size());
    char* c = colors->data();
    for (const Rgb8& rgb : mesh.colors) {
      *c++ = static_cast<char>(rgb[0]);
      *c++ = static_cast<char>(rgb[1]);
      *c++ = static_cast<char>(rgb[2]);
    }
  }
}

Result<TriangleMesh> MeshFromProto(const v1::MeshFrame& frame) {
  HC_RETURN_IF_ERROR(CheckSchemaVersion(frame));
  Status s = ValidateMeshGeometry(frame);
  if (!s.ok()) return s.WithContext("MeshFrame " + std::to_string(frame.frame_id()));
  if (frame.encoding() == v1::GEOMETRY_ENCODING_DRACO) {
    auto mesh = DecodeDraco(frame.draco());
    if (!mesh.ok()) return mesh.status().WithContext("MeshFrame " + std::to_string(frame.frame_id()));
    return mesh;
  }
  TriangleMesh mesh;
  const int nv = frame.vertices_size() / 3;
  mesh.positions.resize(nv);
  const float* v = frame.vertices().data();
  for (int i = 0; i < nv; ++i, v += 3) mesh.positions[i] = Eigen::Vector3d(v[0], v[1], v[2]);
  const int nf = frame.faces_size() / 3;
  mesh.faces.resize(nf);
  const uint32_t* f = frame.faces().data();
  for (int i = 0; i < nf; ++i, f += 3) mesh.faces[i] = {VertexId(f[0]), VertexId(f[1]), VertexId(f[2])};
  if (!frame.colors().empty()) {
    mesh.colors.resize(nv);
    const auto* c = reinterpret_cast<const uint8_t*>(frame.colors().data());
    for (int i = 0; i < nv; ++i, c += 3) mesh.colors[i] = {c[0], c[1], c[2]};
  }
  return mesh;
}

}  // namespace hullcast::proto
