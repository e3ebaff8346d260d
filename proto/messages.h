// The v1 wire messages (proto/hullcast.proto, package hullcast.v1): schema
// version, safe parsing and the semantic checks that the .proto types cannot
// express. A daemon parses every received payload with ParseMessage<T>() and
// then Validate()s it before use; both return errors, never abort, on any
// input (DESIGN.md §6: log, count, drop, continue).
#pragma once

#include <concepts>
#include <cstdint>
#include <string>
#include <string_view>

#include "core/status.h"
#include "proto/hullcast.pb.h"

namespace hullcast::proto {

namespace v1 = ::hullcast::v1;

// Written into `schema_version` of every root message; readers accept only it.
inline constexpr uint32_t kSchemaVersion = 1;
// TrackFrame.vertex_segments entry of a vertex without a primary segment.
inline constexpr uint32_t kNoSegment = 0xFFFFFFFFu;
// TrackPoints.vertex_ids entry of a track not attached to a mesh vertex.
inline constexpr uint32_t kNoVertex = 0xFFFFFFFFu;

// Root messages are the ones with a schema_version field.
template <typename T>
concept VersionedMessage = requires(const T& m) {
  { m.schema_version() } -> std::convertible_to<uint32_t>;
};

// OK when `version` is kSchemaVersion; otherwise InvalidArgument naming the type.
Status CheckSchemaVersion(uint32_t version, std::string_view type_name);
template <VersionedMessage T>
Status CheckSchemaVersion(const T& message) {
  return CheckSchemaVersion(message.schema_version(), T::descriptor()->full_name());
}

// Parses wire bytes into `message` (cleared first). DataLoss on truncated or
// garbage bytes, InvalidArgument when larger than protobuf's 2 GiB limit.
// Never aborts. Protobuf's own log lines (e.g. invalid UTF-8 in a string
// field) are routed to the "core" spdlog category at debug level, so a stream
// of garbage does not flood stderr.
Status ParseInto(std::string_view bytes, google::protobuf::Message* message);

// Parses and, for root messages, checks schema_version. Semantic validation
// is separate (Validate below) because it costs a pass over bulk arrays that
// a forwarding process (gateway, recorder) does not need.
template <typename T>
Result<T> ParseMessage(std::string_view bytes) {
  T message;
  HC_RETURN_IF_ERROR(ParseInto(bytes, &message));
  if constexpr (VersionedMessage<T>) {
    HC_RETURN_IF_ERROR(CheckSchemaVersion(message));
  }
  return message;
}

// Parse + schema version + Validate in one call.
template <typename T>
Result<T> ParseAndValidate(std::string_view bytes);

// Semantic validation of each root message: schema version, array sizes,
// index ranges, finiteness, consistency between fields. InvalidArgument with
// the field path on the first violation.
Status Validate(const v1::CameraInfo& m);
Status Validate(const v1::Calibration& m);
Status Validate(const v1::SilhouetteFrame& m);
Status Validate(const v1::ViewSet& m);
Status Validate(const v1::MeshFrame& m);
Status Validate(const v1::TrackFrame& m);
Status Validate(const v1::Health& m);
Status Validate(const v1::ControlRequest& m);
Status Validate(const v1::ControlReply& m);
Status Validate(const v1::RecordingIndex& m);

// Checks shared by Validate and the conversions (proto/convert.h).
Status ValidateRigid(const v1::Rigid3& m);         // sizes 9 + 3, finite, rotation orthonormal det +1
Status ValidateCameraGeometry(const v1::CameraInfo& m);  // size, K, distortion, pose
// A ring of at least 3 finite points, even count of coordinates, inside the
// image extended by one pixel when width/height > 0 (tolerates both the
// pixel-centre and pixel-edge conventions), non-zero area.
Status ValidateRing(const v1::Ring& ring, uint32_t width, uint32_t height);
Status ValidateMeshGeometry(const v1::MeshFrame& m);  // RAW arrays or a Draco payload

template <typename T>
Result<T> ParseAndValidate(std::string_view bytes) {
  HC_ASSIGN_OR_RETURN(T message, ParseMessage<T>(bytes));
  HC_RETURN_IF_ERROR(Validate(message));
  return message;
}

}  // namespace hullcast::proto
