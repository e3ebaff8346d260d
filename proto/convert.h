// Conversions between core types and the v1 wire messages. Encoding never
// fails; decoding validates the message semantically first (proto/messages.h)
// and returns InvalidArgument naming the offending field, so a stage never
// sees an index out of range or a ring with two points.
#pragma once

#include <string>
#include <vector>

#include "core/camera.h"
#include "core/ids.h"
#include "core/mesh.h"
#include "core/polygon.h"
#include "core/rigid3.h"
#include "core/status.h"
#include "proto/messages.h"

namespace hullcast::proto {

// Rigid3d ↔ Rigid3 (row-major rotation).
void RigidToProto(const Rigid3d& rigid, v1::Rigid3* out);
Result<Rigid3d> RigidFromProto(const v1::Rigid3& m);

// Who a camera is in the room; the geometry is core's Camera.
struct CameraIdentity {
  std::string id;      // capture topic, e.g. "cam03"
  CameraIndex index;   // position in the calibration
  std::string serial;
  std::string host;
};

// Distortion is written with the fewest coefficients that hold it: 0 when
// zero, 5 (k1 k2 p1 p2 k3) without the rational part, else 8.
v1::CameraInfo ToCameraInfo(const Camera& camera, const CameraIdentity& identity);
// Checks schema version and geometry (ValidateCameraGeometry); the id may be empty.
Result<Camera> CameraFromInfo(const v1::CameraInfo& info);
CameraIdentity IdentityFromInfo(const v1::CameraInfo& info);

// Cameras of a validated Calibration, ordered by index.
Result<std::vector<Camera>> CamerasFromCalibration(const v1::Calibration& calibration);

// Replaces frame->polygons with the silhouette; coordinates are rounded to
// float (see the precision note in hullcast.proto). Other fields untouched.
void SilhouetteToProto(const Silhouette& silhouette, v1::SilhouetteFrame* frame);
// Validates the whole frame (Validate(SilhouetteFrame)) and decodes its
// polygons. Rings are re-oriented if needed (outer positive, holes negative,
// core/polygon.h), so a producer with the opposite winding is accepted.
Result<Silhouette> SilhouetteFromProto(const v1::SilhouetteFrame& frame);

// Replaces the geometry of `frame` (vertices, faces, colours; encoding RAW,
// Draco payload cleared). Positions are rounded to float. Normals and integer
// attributes are not sent (a consumer recomputes normals; segment ids travel
// in TrackFrame).
void MeshToProto(const TriangleMesh& mesh, v1::MeshFrame* frame);
// Decodes the geometry after ValidateMeshGeometry: RAW arrays, or the Draco
// payload (proto/draco_codec.h; DataLoss when it does not decode).
Result<TriangleMesh> MeshFromProto(const v1::MeshFrame& frame);

}  // namespace hullcast::proto
