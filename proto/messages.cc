#include "proto/messages.h"

#include <climits>
#include <cmath>
#include <set>
#include <string>
#include <unordered_set>

#include "core/transport.h"

namespace hullcast::proto {
namespace {

Status Invalid(std::string_view type, const std::string& what) {
  return InvalidArgumentError(std::string(type) + ": " + what);
}

bool AllFinite(const google::protobuf::RepeatedField<double>& values) {
  for (double v : values) {
    if (!std::isfinite(v)) return false;
  }
  return true;
}
bool AllFinite(const google::protobuf::RepeatedField<float>& values) {
  for (float v : values) {
    if (!std::isfinite(v)) return false;
  }
  return true;
}

// Relative paths without ".." components: a recording index must not point
// outside its folder.
bool IsSafeRelativePath(const std::string& path) {
  if (path.empty() || path.front() == '/') return false;
  size_t start = 0;
  while (start <= path.size()) {
    size_t end = path.find('/', start);
    if (end == std::string::npos) end = path.size();
    if (path.compare(start, end - start, "..") == 0 && end - start == 2) return false;
    start = end + 1;
  }
  return path.find('\0') == std::string::npos;
}

}  // namespace

Status CheckSchemaVersion(uint32_t version, std::string_view type_name) {
  if (version == kSchemaVersion) return Status::Ok();
  return Invalid(type_name, "schema_version " + std::to_string(version) + ", expected " +
                                std::to_string(kSchemaVersion));
}

Status ParseInto(std::string_view bytes, google::protobuf::Message* message) {
  return transport::ParseProto(bytes, message);
}

Status ValidateRigid(const v1::Rigid3& m) {
  if (m.rotation_size() != 9) {
    return InvalidArgumentError("rotation has " + std::to_string(m.rotation_size()) + " values, expected 9");
  }
  if (m.translation_size() != 3) {
    return InvalidArgumentError("translation has " + std::to_string(m.translation_size()) +
                                " values, expected 3");
  }
  if (!AllFinite(m.rotation()) || !AllFinite(m.translation())) {
    return InvalidArgumentError("non-finite rigid transform");
  }
  // R^T R = I and det R = +1, to a tolerance that admits float round trips
  // of calibration files written with 6–9 significant digits.
  const auto& r = m.rotation();
  double max_err = 0;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      double dot = 0;
      for (int k = 0; k < 3; ++k) dot += r[3 * k + i] * r[3 * k + j];
      max_err = std::max(max_err, std::abs(dot - (i == j ? 1.0 : 0.0)));
    }
  }
  const double det = r[0] * (r[4] * r[8] - r[5] * r[7]) - r[1] * (r[3] * r[8] - r[5] * r[6]) +
                     r[2] * (r[3] * r[7] - r[4] * r[6]);
  if (max_err > 1e-5 || det <= 0) {
    return InvalidArgumentError("rotation is not orthonormal right-handed (|RtR-I| = " +
                                std::to_string(max_err) + ", det = " + std::to_string(det) + ")");
  }
  return Status::Ok();
}

Status ValidateCameraGeometry(const v1::CameraInfo& m) {
  const std::string type = "CameraInfo '" + m.id() + "'";
  if (m.width() == 0 || m.height() == 0 || m.width() > (1u << 16) || m.height() > (1u << 16)) {
    return Invalid(type, "image size " + std::to_string(m.width()) + "x" + std::to_string(m.height()) +
                             " out of range (1..65536)");
  }
  if (m.k_size() != 9) return Invalid(type, "k has " + std::to_string(m.k_size()) + " values, expected 9");
  if (!AllFinite(m.k())) return Invalid(type, "k is not finite");
  const auto& k = m.k();
  if (k[3] != 0 || k[6] != 0 || k[7] != 0 || std::abs(k[8] - 1.0) > 1e-9) {
    return Invalid(type, "k is not upper triangular with k[2][2] = 1");
  }
  if (!(k[0] > 0) || !(k[4] > 0)) return Invalid(type, "k focal lengths must be positive");
  const int nd = m.distortion_size();
  if (nd != 0 && nd != 4 && nd != 5 && nd != 8) {
    return Invalid(type, "distortion has " + std::to_string(nd) + " coefficients, expected 0, 4, 5 or 8");
  }
  if (!AllFinite(m.distortion())) return Invalid(type, "distortion is not finite");
  if (!m.has_cam_from_world()) return Invalid(type, "cam_from_world missing");
  Status pose = ValidateRigid(m.cam_from_world());
  if (!pose.ok()) return pose.WithContext(type + ": cam_from_world");
  return Status::Ok();
}

Status Validate(const v1::CameraInfo& m) {
  HC_RETURN_IF_ERROR(CheckSchemaVersion(m));
  if (m.id().empty()) return InvalidArgumentError("CameraInfo: empty id");
  return ValidateCameraGeometry(m);
}

Status Validate(const v1::Calibration& m) {
  HC_RETURN_IF_ERROR(CheckSchemaVersion(m));
  const int n = m.cameras_size();
  std::vector<bool> seen(n, false);
  std::unordered_set<std::string> ids;
  for (int i = 0; i < n; ++i) {
    const auto& cam = m.cameras(i);
    Status s = Validate(cam);
    if (!s.ok()) return s.WithContext("Calibration: cameras[" + std::to_string(i) + "]");
    if (cam.index() >= static_cast<uint32_t>(n) || seen[cam.index()]) {
      return InvalidArgumentError("Calibration: camera indices must be unique and in 0.." +
                                  std::to_string(n - 1) + " (cameras[" + std::to_string(i) +
                                  "].index = " + std::to_string(cam.index()) + ")");
    }
    seen[cam.index()] = true;
    if (!ids.insert(cam.id()).second) return InvalidArgumentError("Calibration: duplicate camera id '" + cam.id() + "'");
  }
  return Status::Ok();
}

Status ValidateRing(const v1::Ring& ring, uint32_t width, uint32_t height) {
  const int n = ring.xy_size();
  if (n % 2 != 0) return InvalidArgumentError("ring has an odd number of coordinates (" + std::to_string(n) + ")");
  if (n < 6) return InvalidArgumentError("ring has " + std::to_string(n / 2) + " points, needs at least 3");
  if (!AllFinite(ring.xy())) return InvalidArgumentError("ring has non-finite coordinates");
  const auto& xy = ring.xy();
  if (width > 0 && height > 0) {
    const float max_x = static_cast<float>(width), max_y = static_cast<float>(height);
    for (int i = 0; i < n; i += 2) {
      if (xy[i] < -1.0f || xy[i] > max_x || xy[i + 1] < -1.0f || xy[i + 1] > max_y) {
        return InvalidArgumentError("ring point (" + std::to_string(xy[i]) + ", " + std::to_string(xy[i + 1]) +
                                    ") outside the " + std::to_string(width) + "x" + std::to_string(height) +
                                    " image");
      }
    }
  }
  double area2 = 0;  // shoelace, in double so long rings do not lose it
  for (int i = 0; i < n; i += 2) {
    const int j = (i + 2) % n;
    area2 += static_cast<double>(xy[i]) * xy[j + 1] - static_cast<double>(xy[j]) * xy[i + 1];
  }
  if (area2 == 0) return InvalidArgumentError("ring has zero area");
  return Status::Ok();
}

Status Validate(const v1::SilhouetteFrame& m) {
  HC_RETURN_IF_ERROR(CheckSchemaVersion(m));
  const std::string type = "SilhouetteFrame '" + m.camera_id() + "' frame " + std::to_string(m.frame_id());
  if (m.camera_id().empty()) return Invalid(type, "empty camera_id");
  if (m.width() == 0 || m.height() == 0 || m.width() > (1u << 16) || m.height() > (1u << 16)) {
    return Invalid(type, "image size " + std::to_string(m.width()) + "x" + std::to_string(m.height()) +
                             " out of range (1..65536)");
  }
  for (int p = 0; p < m.polygons_size(); ++p) {
    const auto& poly = m.polygons(p);
    const std::string where = "polygons[" + std::to_string(p) + "]";
    if (!poly.has_outer()) return Invalid(type, where + ": outer ring missing");
    Status s = ValidateRing(poly.outer(), m.width(), m.height());
    if (!s.ok()) return s.WithContext(type + ": " + where + ".outer");
    for (int h = 0; h < poly.holes_size(); ++h) {
      s = ValidateRing(poly.holes(h), m.width(), m.height());
      if (!s.ok()) return s.WithContext(type + ": " + where + ".holes[" + std::to_string(h) + "]");
    }
  }
  if (!m.jpeg().empty()) {
    if (m.jpeg().size() < 4 || static_cast<uint8_t>(m.jpeg()[0]) != 0xFF || static_cast<uint8_t>(m.jpeg()[1]) != 0xD8) {
      return Invalid(type, "jpeg does not start with a JPEG SOI marker");
    }
    if (m.jpeg_downscale() < 1 || m.jpeg_downscale() > m.width()) {
      return Invalid(type, "jpeg_downscale " + std::to_string(m.jpeg_downscale()) + " out of range");
    }
  }
  return Status::Ok();
}

Status Validate(const v1::ViewSet& m) {
  HC_RETURN_IF_ERROR(CheckSchemaVersion(m));
  const std::string type = "ViewSet frame " + std::to_string(m.frame_id());
  std::set<std::string> expected(m.expected_camera_ids().begin(), m.expected_camera_ids().end());
  if (expected.size() != static_cast<size_t>(m.expected_camera_ids_size())) {
    return Invalid(type, "duplicate expected camera id");
  }
  std::set<std::string> present;
  for (int i = 0; i < m.views_size(); ++i) {
    const auto& view = m.views(i);
    Status s = Validate(view);
    if (!s.ok()) return s.WithContext(type + ": views[" + std::to_string(i) + "]");
    if (view.frame_id() != m.frame_id()) {
      return Invalid(type, "views[" + std::to_string(i) + "] has frame_id " + std::to_string(view.frame_id()));
    }
    if (!present.insert(view.camera_id()).second) return Invalid(type, "two views of camera '" + view.camera_id() + "'");
    if (!expected.empty() && !expected.count(view.camera_id())) {
      return Invalid(type, "view of unexpected camera '" + view.camera_id() + "'");
    }
  }
  std::set<std::string> missing;
  for (const auto& id : m.missing_camera_ids()) {
    if (!missing.insert(id).second) return Invalid(type, "duplicate missing camera id '" + id + "'");
    if (present.count(id)) return Invalid(type, "camera '" + id + "' both present and missing");
    if (!expected.count(id)) return Invalid(type, "missing camera '" + id + "' was not expected");
  }
  if (!missing.empty() && !m.partial()) return Invalid(type, "cameras missing but partial not set");
  return Status::Ok();
}

Status ValidateMeshGeometry(const v1::MeshFrame& m) {
  switch (m.encoding()) {
    case v1::GEOMETRY_ENCODING_RAW: {
      if (!m.draco().empty()) return InvalidArgumentError("raw encoding with a Draco payload");
      if (m.vertices_size() % 3 != 0) {
        return InvalidArgumentError(std::to_string(m.vertices_size()) + " vertex coordinates, not a multiple of 3");
      }
      if (m.faces_size() % 3 != 0) {
        return InvalidArgumentError(std::to_string(m.faces_size()) + " face indices, not a multiple of 3");
      }
      const uint64_t n = static_cast<uint64_t>(m.vertices_size()) / 3;
      if (!AllFinite(m.vertices())) return InvalidArgumentError("non-finite vertex coordinates");
      for (int i = 0; i < m.faces_size(); ++i) {
        if (m.faces(i) >= n) {
          return InvalidArgumentError("face " + std::to_string(i / 3) + " references vertex " +
                                      std::to_string(m.faces(i)) + " of " + std::to_string(n));
        }
      }
      if (!m.colors().empty() && m.colors().size() != 3 * n) {
        return InvalidArgumentError(std::to_string(m.colors().size()) + " colour bytes for " + std::to_string(n) +
                                    " vertices (expected 0 or 3 per vertex)");
      }
      return Status::Ok();
    }
    case v1::GEOMETRY_ENCODING_DRACO:
      if (m.draco().empty()) return InvalidArgumentError("Draco encoding without a payload");
      if (m.vertices_size() || m.faces_size() || !m.colors().empty()) {
        return InvalidArgumentError("Draco encoding with raw arrays as well");
      }
      return Status::Ok();
    default:
      return InvalidArgumentError("unknown geometry encoding " + std::to_string(static_cast<int>(m.encoding())));
  }
}

Status Validate(const v1::MeshFrame& m) {
  HC_RETURN_IF_ERROR(CheckSchemaVersion(m));
  Status s = ValidateMeshGeometry(m);
  if (!s.ok()) return s.WithContext("MeshFrame " + std::to_string(m.frame_id()));
  return Status::Ok();
}

Status Validate(const v1::TrackFrame& m) {
  HC_RETURN_IF_ERROR(CheckSchemaVersion(m));
  const std::string type = "TrackFrame " + std::to_string(m.frame_id());
  const uint32_t nv = m.vertex_count();
  std::unordered_set<uint32_t> segment_ids;
  for (int i = 0; i < m.segments_size(); ++i) {
    const auto& seg = m.segments(i);
    const std::string where = "segments[" + std::to_string(i) + "]";
    if (seg.id() == kNoSegment) return Invalid(type, where + ": id is the reserved kNoSegment");
    if (!segment_ids.insert(seg.id()).second) return Invalid(type, where + ": duplicate id " + std::to_string(seg.id()));
    if (!(seg.reliability() >= 0 && seg.reliability() <= 1)) return Invalid(type, where + ": reliability not in [0, 1]");
    if (!seg.has_frame_from_seed()) return Invalid(type, where + ": frame_from_seed missing");
    Status s = ValidateRigid(seg.frame_from_seed());
    if (!s.ok()) return s.WithContext(type + ": " + where + ".frame_from_seed");
    if (seg.seed_frame_id() > m.frame_id()) return Invalid(type, where + ": seed frame after this frame");
  }
  if (m.vertex_segments_size() != 0 && static_cast<uint32_t>(m.vertex_segments_size()) != nv) {
    return Invalid(type, std::to_string(m.vertex_segments_size()) + " vertex_segments for " + std::to_string(nv) +
                             " vertices");
  }
  for (uint32_t s : m.vertex_segments()) {
    if (s != kNoSegment && !segment_ids.count(s)) return Invalid(type, "vertex_segments references unknown segment " + std::to_string(s));
  }
  const auto& ov = m.overlaps();
  if (ov.vertex_ids_size() != ov.segment_ids_size() || ov.weights_size() != ov.vertex_ids_size()) {
    return Invalid(type, "overlaps arrays differ in length");
  }
  for (int i = 0; i < ov.vertex_ids_size(); ++i) {
    if (ov.vertex_ids(i) >= nv) return Invalid(type, "overlaps vertex " + std::to_string(ov.vertex_ids(i)) + " out of range");
    if (!segment_ids.count(ov.segment_ids(i))) return Invalid(type, "overlaps references unknown segment " + std::to_string(ov.segment_ids(i)));
    if (!(ov.weights(i) >= 0 && ov.weights(i) <= 1)) return Invalid(type, "overlaps weight not in [0, 1]");
  }
  const auto& pts = m.points();
  if (pts.vertex_ids_size() != pts.track_ids_size() ||
      static_cast<int64_t>(pts.positions_size()) != 3 * static_cast<int64_t>(pts.track_ids_size())) {
    return Invalid(type, "points arrays differ in length (need 1 vertex id and 3 coordinates per track)");
  }
  if (!AllFinite(pts.positions())) return Invalid(type, "points have non-finite positions");
  for (uint32_t v : pts.vertex_ids()) {
    if (v != kNoVertex && v >= nv) return Invalid(type, "points vertex " + std::to_string(v) + " out of range");
  }
  for (int i = 0; i < m.trajectories_size(); ++i) {
    const auto& t = m.trajectories(i);
    if (t.positions_size() % 3 != 0) return Invalid(type, "trajectories[" + std::to_string(i) + "] positions not xyz triples");
    if (!AllFinite(t.positions())) return Invalid(type, "trajectories[" + std::to_string(i) + "] non-finite");
  }
  return Status::Ok();
}

Status Validate(const v1::Health& m) {
  HC_RETURN_IF_ERROR(CheckSchemaVersion(m));
  for (int i = 0; i < m.cameras_size(); ++i) {
    const auto& c = m.cameras(i);
    if (c.id().empty()) return InvalidArgumentError("Health: cameras[" + std::to_string(i) + "] empty id");
    if (!(c.fps() >= 0) || !std::isfinite(c.fps())) return InvalidArgumentError("Health: camera '" + c.id() + "' fps invalid");
    if (!std::isfinite(c.background_age_s())) return InvalidArgumentError("Health: camera '" + c.id() + "' background age not finite");
  }
  for (int i = 0; i < m.stages_size(); ++i) {
    if (m.stages(i).stage().empty()) return InvalidArgumentError("Health: stages[" + std::to_string(i) + "] empty name");
    if (!std::isfinite(m.stages(i).latency_ms())) return InvalidArgumentError("Health: stage '" + m.stages(i).stage() + "' latency not finite");
  }
  return Status::Ok();
}

Status Validate(const v1::ControlRequest& m) {
  HC_RETURN_IF_ERROR(CheckSchemaVersion(m));
  switch (m.command_case()) {
    case v1::ControlRequest::COMMAND_NOT_SET:
      return InvalidArgumentError("ControlRequest: no command");
    case v1::ControlRequest::kStartRecording:
      if (m.start_recording().path().empty()) return InvalidArgumentError("ControlRequest: start_recording without path");
      return Status::Ok();
    case v1::ControlRequest::kSetExposure:
      if (m.set_exposure().camera_id().empty()) return InvalidArgumentError("ControlRequest: set_exposure without camera id");
      if (!(m.set_exposure().exposure_us() > 0) || !std::isfinite(m.set_exposure().exposure_us())) {
        return InvalidArgumentError("ControlRequest: set_exposure needs a positive finite exposure");
      }
      return Status::Ok();
    case v1::ControlRequest::kSetGain:
      if (m.set_gain().camera_id().empty()) return InvalidArgumentError("ControlRequest: set_gain without camera id");
      if (!std::isfinite(m.set_gain().gain_db())) return InvalidArgumentError("ControlRequest: set_gain not finite");
      return Status::Ok();
    case v1::ControlRequest::kLearnBackground:
      for (const auto& id : m.learn_background().camera_ids()) {
        if (id.empty()) return InvalidArgumentError("ControlRequest: learn_background with an empty camera id");
      }
      return Status::Ok();
    case v1::ControlRequest::kStopRecording:
    case v1::ControlRequest::kListCameras:
      return Status::Ok();
  }
  return InvalidArgumentError("ControlRequest: unknown command");
}

Status Validate(const v1::ControlReply& m) {
  HC_RETURN_IF_ERROR(CheckSchemaVersion(m));
  if (m.status_code() > static_cast<uint32_t>(StatusCode::kInternal)) {
    return InvalidArgumentError("ControlReply: unknown status_code " + std::to_string(m.status_code()));
  }
  if (m.ok() != (m.status_code() == 0)) return InvalidArgumentError("ControlReply: ok disagrees with status_code");
  if (!m.ok() && m.error().empty()) return InvalidArgumentError("ControlReply: failure without an error message");
  if (m.has_cameras()) {
    for (int i = 0; i < m.cameras().cameras_size(); ++i) {
      Status s = Validate(m.cameras().cameras(i));
      if (!s.ok()) return s.WithContext("ControlReply: cameras[" + std::to_string(i) + "]");
    }
  }
  return Status::Ok();
}

Status Validate(const v1::RecordingIndex& m) {
  HC_RETURN_IF_ERROR(CheckSchemaVersion(m));
  for (int i = 0; i < m.entries_size(); ++i) {
    const auto& e = m.entries(i);
    const std::string where = "RecordingIndex: entries[" + std::to_string(i) + "]";
    if (e.topic().empty()) return InvalidArgumentError(where + ": empty topic");
    if (!IsSafeRelativePath(e.chunk_file())) {
      return InvalidArgumentError(where + ": chunk_file '" + e.chunk_file() + "' is not a relative path inside the recording");
    }
    if (e.offset() > UINT64_MAX - e.size()) return InvalidArgumentError(where + ": offset + size overflows");
  }
  return Status::Ok();
}

}  // namespace hullcast::proto
