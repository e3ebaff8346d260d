#include "recon/draco_codec.h"

#include <memory>

#include <draco/attributes/geometry_attribute.h>
#include <draco/compression/decode.h>
#include <draco/compression/encode.h>
#include <draco/mesh/mesh.h>

namespace hullcast::recon {

Status DracoOptions::Validate() const {
  if (position_bits < 1 || position_bits > 30) return InvalidArgumentError("position_bits must be in [1, 30]");
  if (colour_bits < 1 || colour_bits > 8) return InvalidArgumentError("colour_bits must be in [1, 8]");
  if (speed < 0 || speed > 10) return InvalidArgumentError("speed must be in [0, 10]");
  return Status::Ok();
}

Result<std::string> EncodeDraco(const TriangleMesh& mesh, const DracoOptions& options) {
  HC_RETURN_IF_ERROR(options.Validate());
  if (!mesh.IsConsistent()) return InvalidArgumentError("EncodeDraco: inconsistent mesh");
  if (mesh.num_faces() == 0) return InvalidArgumentError("EncodeDraco: mesh has no faces");
  draco::Mesh dm;
  const size_t nv = mesh.num_vertices();
  dm.set_num_points(uint32_t(nv));
  draco::GeometryAttribute pos;
  pos.Init(draco::GeometryAttribute::POSITION, nullptr, 3, draco::DT_FLOAT32, false, sizeof(float) * 3, 0);
  const int pa = dm.AddAttribute(pos, true, uint32_t(nv));
  for (size_t i = 0; i < nv; ++i) {
    const float v[3] = {float(mesh.positions[i].x()), float(mesh.positions[i].y()), float(mesh.positions[i].z())};
    dm.attribute(pa)->SetAttributeValue(draco::AttributeValueIndex(uint32_t(i)), v);
  }
  if (mesh.has_colors()) {
    draco::GeometryAttribute col;
    col.Init(draco::GeometryAttribute::COLOR, nullptr, 3, draco::DT_UINT8, true, 3, 0);
    const int ca = dm.AddAttribute(col, true, uint32_t(nv));
    for (size_t i = 0; i < nv; ++i) {
      dm.attribute(ca)->SetAttributeValue(draco::AttributeValueIndex(uint32_t(i)), mesh.colors[i].data());
    }
  }
  for (const Triangle& t : mesh.faces) {
    dm.AddFace({draco::PointIndex(t[0].value), draco::PointIndex(t[1].value), draco::PointIndex(t[2].value)});
  }
  draco::Encoder enc;
  enc.SetAttributeQuantization(draco::GeometryAttribute::POSITION, options.position_bits);
  enc.SetAttributeQuantization(draco::GeometryAttribute::COLOR, options.colour_bits);
  enc.SetSpeedOptions(options.speed, options.speed);
  draco::EncoderBuffer buf;
  const draco::Status st = enc.EncodeMeshToBuffer(dm, &buf);
  if (!st.ok()) return InternalError(std::string("Draco encode: ") + st.error_msg());
  return std::string(buf.data(), buf.size());
}

Result<TriangleMesh> DecodeDraco(std::string_view data) {
  draco::DecoderBuffer buf;
  buf.Init(data.data(), data.size());
  draco::Decoder dec;
  auto res = dec.DecodeMeshFromBuffer(&buf);
  if (!res.ok()) return DataLossError(std::string("Draco decode: ") + res.status().error_msg());
  const std::unique_ptr<draco::Mesh> dm = std::move(res).value();
  const draco::PointAttribute* pa = dm->GetNamedAttribute(draco::GeometryAttribute::POSITION);
  if (!pa || pa->num_components() != 3) return DataLossError("Draco decode: no 3D positions");
  const draco::PointAttribute* ca = dm->GetNamedAttribute(draco::GeometryAttribute::COLOR);
  TriangleMesh m;
  m.positions.resize(dm->num_points());
  if (ca && ca->num_components() >= 3) m.colors.resize(dm->num_points());
  for (uint32_t i = 0; i < dm->num_points(); ++i) {
    float v[3];
    pa->GetMappedValue(draco::PointIndex(i), v);
    m.positions[i] = Eigen::Vector3d(v[0], v[1], v[2]);
    if (!m.colors.empty()) {
      uint8_t c[4] = {0, 0, 0, 0};
      ca->GetMappedValue(draco::PointIndex(i), c);
      m.colors[i] = {c[0], c[1], c[2]};
    }
  }
  m.faces.reserve(dm->num_faces());
  for (uint32_t f = 0; f < dm->num_faces(); ++f) {
    const auto& face = dm->face(draco::FaceIndex(f));
    m.faces.push_back({VertexId(face[0].value()), VertexId(face[1].value()), VertexId(face[2].value())});
  }
  if (!m.IsConsistent()) return DataLossError("Draco decode: inconsistent mesh");
  return m;
}

}  // namespace hullcast::recon
