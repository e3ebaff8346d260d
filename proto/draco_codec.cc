#include "proto/draco_codec.h"

#include <cmath>
#include <limits>
#include <memory>

#include <draco/compression/decode.h>
#include <draco/compression/encode.h>
#include <draco/mesh/mesh.h>

#include "proto/convert.h"

namespace hullcast::proto {

Status DracoOptions::Validate() const {
  if (position_bits < 1 || position_bits > 30) return InvalidArgumentError("position_bits must be in 1..30");
  if (speed < 0 || speed > 10) return InvalidArgumentError("speed must be in 0..10");
  return Status::Ok();
}

Result<std::string> EncodeDraco(const TriangleMesh& mesh, const DracoOptions& options) {
  HC_RETURN_IF_ERROR(options.Validate());
  const size_t nv = mesh.positions.size();
  // Draco 1.5's position quantizer reads the first position unconditionally
  // (a segfault on a mesh without vertices, e.g. the empty stage): refused
  // here, so every caller gets an error instead; callers send such meshes RAW.
  if (nv == 0 || mesh.faces.empty()) return InvalidArgumentError("Draco cannot encode an empty mesh (send it RAW)");
  if (nv > static_cast<size_t>(std::numeric_limits<int32_t>::max())) {
    return InvalidArgumentError("too many vertices for Draco");
  }
  for (const Triangle& t : mesh.faces) {
    for (VertexId v : t) {
      if (v.value >= nv) return InvalidArgumentError("face references vertex " + std::to_string(v.value) + " of " + std::to_string(nv));
    }
  }
  draco::Mesh dm;
  dm.set_num_points(static_cast<uint32_t>(nv));
  draco::GeometryAttribute pos;
  pos.Init(draco::GeometryAttribute::POSITION, nullptr, 3, draco::DT_FLOAT32, false, sizeof(float) * 3, 0);
  const int pos_id = dm.AddAttribute(pos, true, static_cast<uint32_t>(nv));
  if (pos_id < 0) return InternalError("Draco: cannot add the position attribute");
  draco::PointAttribute* pa = dm.attribute(pos_id);
  for (size_t i = 0; i < nv; ++i) {
    const Eigen::Vector3d& p = mesh.positions[i];
    if (!p.allFinite()) return InvalidArgumentError("vertex " + std::to_string(i) + " is not finite");
    const float xyz[3] = {static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z())};
    pa->SetAttributeValue(draco::AttributeValueIndex(static_cast<uint32_t>(i)), xyz);
  }
  if (!mesh.colors.empty() && mesh.colors.size() == nv) {
    draco::GeometryAttribute col;
    col.Init(draco::GeometryAttribute::COLOR, nullptr, 3, draco::DT_UINT8, true, 3, 0);
    const int col_id = dm.AddAttribute(col, true, static_cast<uint32_t>(nv));
    if (col_id < 0) return InternalError("Draco: cannot add the colour attribute");
    draco::PointAttribute* ca = dm.attribute(col_id);
    for (size_t i = 0; i < nv; ++i) {
      ca->SetAttributeValue(draco::AttributeValueIndex(static_cast<uint32_t>(i)), mesh.colors[i].data());
    }
  }
  dm.SetNumFaces(mesh.faces.size());
  for (size_t f = 0; f < mesh.faces.size(); ++f) {
    const Triangle& t = mesh.faces[f];
    dm.SetFace(draco::FaceIndex(static_cast<uint32_t>(f)),
               {draco::PointIndex(t[0].value), draco::PointIndex(t[1].value), draco::PointIndex(t[2].value)});
  }

  draco::Encoder encoder;
  encoder.SetAttributeQuantization(draco::GeometryAttribute::POSITION, options.position_bits);
  encoder.SetSpeedOptions(options.speed, options.speed);
  encoder.SetEncodingMethod(options.preserve_order ? draco::MESH_SEQUENTIAL_ENCODING
                                                   : draco::MESH_EDGEBREAKER_ENCODING);
  draco::EncoderBuffer buffer;
  const draco::Status status = encoder.EncodeMeshToBuffer(dm, &buffer);
  if (!status.ok()) return InternalError(std::string("Draco encode: ") + status.error_msg());
  return std::string(buffer.data(), buffer.size());
}

Result<TriangleMesh> DecodeDraco(std::string_view bytes) {
  draco::DecoderBuffer buffer;
  buffer.Init(bytes.data(), bytes.size());
  draco::Decoder decoder;
  auto decoded = decoder.DecodeMeshFromBuffer(&buffer);
  if (!decoded.ok()) return DataLossError(std::string("Draco decode: ") + decoded.status().error_msg());
  const std::unique_ptr<draco::Mesh> dm = std::move(decoded).value();
  if (!dm) return DataLossError("Draco decode: no mesh");
  const uint32_t nv = dm->num_points();
  const draco::PointAttribute* pa = dm->GetNamedAttribute(draco::GeometryAttribute::POSITION);
  if (pa == nullptr || pa->num_components() != 3) return DataLossError("Draco mesh without 3D positions");
  // Guard every index the payload supplies: a corrupt mapping must not read
  // outside the attribute buffer.
  auto mapped = [nv](const draco::PointAttribute* a, uint32_t i) -> int64_t {
    if (i >= nv) return -1;
    const uint32_t v = a->mapped_index(draco::PointIndex(i)).value();
    return v < a->size() ? static_cast<int64_t>(v) : -1;
  };
  TriangleMesh mesh;
  mesh.positions.resize(nv);
  for (uint32_t i = 0; i < nv; ++i) {
    const int64_t v = mapped(pa, i);
    float xyz[3];
    if (v < 0 || !pa->ConvertValue<float, 3>(draco::AttributeValueIndex(static_cast<uint32_t>(v)), xyz)) {
      return DataLossError("Draco mesh: bad position of point " + std::to_string(i));
    }
    mesh.positions[i] = Eigen::Vector3d(xyz[0], xyz[1], xyz[2]);
    if (!mesh.positions[i].allFinite()) return DataLossError("Draco mesh: non-finite position");
  }
  const draco::PointAttribute* ca = dm->GetNamedAttribute(draco::GeometryAttribute::COLOR);
  if (ca != nullptr && ca->num_components() >= 3) {
    mesh.colors.resize(nv);
    for (uint32_t i = 0; i < nv; ++i) {
      const int64_t v = mapped(ca, i);
      uint8_t rgb[4] = {0, 0, 0, 0};
      if (v < 0 || !ca->ConvertValue<uint8_t>(draco::AttributeValueIndex(static_cast<uint32_t>(v)),
                                                static_cast<int8_t>(std::min<int>(ca->num_components(), 4)), rgb)) {
        return DataLossError("Draco mesh: bad colour of point " + std::to_string(i));
      }
      mesh.colors[i] = {rgb[0], rgb[1], rgb[2]};
    }
  }
  mesh.faces.resize(dm->num_faces());
  for (uint32_t f = 0; f < dm->num_faces(); ++f) {
    const draco::Mesh::Face& face = dm->face(draco::FaceIndex(f));
    for (int k = 0; k < 3; ++k) {
      const uint32_t v = face[k].value();
      if (v >= nv) return DataLossError("Draco mesh: face " + std::to_string(f) + " references point " + std::to_string(v));
      mesh.faces[f][k] = VertexId(v);
    }
  }
  return mesh;
}

Status CompressMeshFrame(v1::MeshFrame* frame, const DracoOptions& options) {
  if (frame->encoding() == v1::GEOMETRY_ENCODING_DRACO) return Status::Ok();
  HC_ASSIGN_OR_RETURN(TriangleMesh mesh, MeshFromProto(*frame));
  HC_ASSIGN_OR_RETURN(std::string payload, EncodeDraco(mesh, options));
  frame->clear_vertices();
  frame->clear_faces();
  frame->clear_colors();
  frame->set_draco(std::move(payload));
  frame->set_encoding(v1::GEOMETRY_ENCODING_DRACO);
  return Status::Ok();
}

Status DecompressMeshFrame(v1::MeshFrame* frame) {
  if (frame->encoding() == v1::GEOMETRY_ENCODING_RAW) return Status::Ok();
  HC_ASSIGN_OR_RETURN(TriangleMesh mesh, MeshFromProto(*frame));
  MeshToProto(mesh, frame);  // sets RAW, clears the payload
  return Status::Ok();
}

}  // namespace hullcast::proto
