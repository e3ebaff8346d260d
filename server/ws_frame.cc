#include "server/ws_frame.h"

#include "proto/convert.h"

#include <google/protobuf/util/json_util.h>

#include <cmath>
#include <cstdio>
#include <cstring>

namespace hullcast::server {
namespace {

static_assert(sizeof(float) == 4 && sizeof(uint32_t) == 4);

size_t Pad4(size_t n) { return (n + 3) & ~size_t{3}; }

template <typename T>
void Put(std::string* out, size_t offset, T value) {
  // x86-64 and every browser are little-endian; memcpy keeps it alignment-safe.
  std::memcpy(out->data() + offset, &value, sizeof(T));
}
template <typename T>
T Get(std::string_view in, size_t offset) {
  T value;
  std::memcpy(&value, in.data() + offset, sizeof(T));
  return value;
}

void WriteHeader(std::string* out, const char magic[4], uint16_t flags, uint64_t frame_id, uint32_t count_a,
                 uint32_t count_b, size_t payload, const WsStamps& stamps) {
  std::memcpy(out->data(), magic, 4);
  Put<uint16_t>(out, 4, kWsVersion);
  Put<uint16_t>(out, 6, flags);
  Put<uint64_t>(out, 8, frame_id);
  Put<uint32_t>(out, 16, count_a);
  Put<uint32_t>(out, 20, count_b);
  Put<uint32_t>(out, 24, static_cast<uint32_t>(payload));
  Put<uint32_t>(out, 28, static_cast<uint32_t>(kWsStampCount));
  for (int i = 0; i < kWsStampCount; ++i) Put<int64_t>(out, 32 + 8 * i, stamps[i]);
}

struct Header {
  uint16_t version, flags;
  uint64_t frame_id;
  uint32_t count_a, count_b, payload, stamp_count;
  WsStamps stamps{};
  size_t payload_offset;
};

Result<Header> ReadHeader(std::string_view in, const char magic[4]) {
  if (in.size() < 32) return DataLossError("ws message: " + std::to_string(in.size()) + " bytes, shorter than a header");
  if (std::memcmp(in.data(), magic, 4) != 0) return DataLossError("ws message: wrong magic");
  Header h;
  h.version = Get<uint16_t>(in, 4);
  if (h.version != kWsVersion) return DataLossError("ws message: version " + std::to_string(h.version));
  h.flags = Get<uint16_t>(in, 6);
  h.frame_id = Get<uint64_t>(in, 8);
  h.count_a = Get<uint32_t>(in, 16);
  h.count_b = Get<uint32_t>(in, 20);
  h.payload = Get<uint32_t>(in, 24);
  h.stamp_count = Get<uint32_t>(in, 28);
  if (h.stamp_count > 1024) return DataLossError("ws message: " + std::to_string(h.stamp_count) + " timestamps");
  h.payload_offset = 32 + size_t{8} * h.stamp_count;
  if (in.size() < h.payload_offset || in.size() - h.payload_offset != h.payload)
    return DataLossError("ws message: payload size " + std::to_string(h.payload) + " does not match " +
                         std::to_string(in.size()) + " bytes");
  for (uint32_t i = 0; i < h.stamp_count && i < uint32_t(kWsStampCount); ++i)
    h.stamps[i] = Get<int64_t>(in, 32 + 8 * i);
  return h;
}

void AppendNumber(std::string* out, double v) {
  char buf[32];
  if (!std::isfinite(v)) v = 0;
  const int n = std::snprintf(buf, sizeof buf, "%.9g", v);
  out->append(buf, n);
}

void AppendStampsJson(std::string* out, const WsStamps& stamps) {
  out->append("{");
  for (int i = 0; i < kWsStampCount; ++i) {
    if (i) out->push_back(',');
    out->append("\"").append(WsStampName(static_cast<WsStamp>(i))).append("\":");
    out->append(std::to_string(stamps[i]));
  }
  out->append("}");
}

}  // namespace

const char* WsStampName(WsStamp stamp) {
  switch (stamp) {
    case WsStamp::kTrigger: return "trigger";
    case WsStamp::kCapture: return "capture";
    case WsStamp::kAssembled: return "assembled";
    case WsStamp::kReconStart: return "recon_start";
    case WsStamp::kReconEnd: return "recon_end";
    case WsStamp::kPublished: return "published";
    case WsStamp::kGatewayReceived: return "gateway_received";
    case WsStamp::kGatewaySent: return "gateway_sent";
    case WsStamp::kCount: break;
  }
  return "?";
}

const char* WsEncodingName(WsEncoding encoding) {
  switch (encoding) {
    case WsEncoding::kRaw: return "raw";
    case WsEncoding::kDraco: return "draco";
    case WsEncoding::kJson: return "json";
  }
  return "?";
}

Result<WsEncoding> ParseWsEncoding(std::string_view name) {
  if (name == "raw" || name.empty()) return WsEncoding::kRaw;
  if (name == "draco") return WsEncoding::kDraco;
  if (name == "json") return WsEncoding::kJson;
  return InvalidArgumentError("encoding '" + std::string(name) + "' is not one of raw, draco, json");
}

WsStamps StampsFromTimes(const proto::v1::StageTimes& t) {
  WsStamps s{};
  s[int(WsStamp::kTrigger)] = t.trigger_wall_ns();
  s[int(WsStamp::kCapture)] = t.capture_wall_ns();
  s[int(WsStamp::kAssembled)] = t.assembled_wall_ns();
  s[int(WsStamp::kReconStart)] = t.recon_start_wall_ns();
  s[int(WsStamp::kReconEnd)] = t.recon_end_wall_ns();
  s[int(WsStamp::kPublished)] = t.published_wall_ns();
  return s;
}

namespace {
Result<std::string> EncodeDracoPayload(const proto::v1::MeshFrame& frame, std::string_view draco, uint32_t vertices,
                                       uint32_t faces, bool colors, const WsStamps& stamps) {
  const size_t payload = Pad4(draco.size());
  std::string out(kWsHeaderBytes + payload, '\0');
  uint16_t flags = kWsFlagDraco;
  if (colors) flags |= kWsFlagColors;
  if (frame.stats().partial()) flags |= kWsFlagPartial;
  WriteHeader(&out, kWsMeshMagic, flags, frame.frame_id(), vertices, faces, payload, stamps);
  std::memcpy(out.data() + kWsHeaderBytes, draco.data(), draco.size());
  return out;
}
}  // namespace

Result<std::string> EncodeWsMesh(const proto::v1::MeshFrame& frame, const WsStamps& stamps) {
  HC_RETURN_IF_ERROR(proto::ValidateMeshGeometry(frame));
  if (frame.encoding() == proto::v1::GEOMETRY_ENCODING_DRACO) {
    // Counts are unknown without decoding; the browser reads them from Draco.
    return EncodeDracoPayload(frame, frame.draco(), 0, 0, false, stamps);
  }
  const uint32_t v = static_cast<uint32_t>(frame.vertices_size() / 3);
  const uint32_t f = static_cast<uint32_t>(frame.faces_size() / 3);
  const bool colors = !frame.colors().empty();
  const size_t pos_bytes = size_t{12} * v, idx_bytes = size_t{12} * f, col_bytes = colors ? size_t{3} * v : 0;
  const size_t payload = pos_bytes + idx_bytes + Pad4(col_bytes);
  std::string out(kWsHeaderBytes + payload, '\0');
  uint16_t flags = 0;
  if (colors) flags |= kWsFlagColors;
  if (frame.stats().partial()) flags |= kWsFlagPartial;
  WriteHeader(&out, kWsMeshMagic, flags, frame.frame_id(), v, f, payload, stamps);
  char* p = out.data() + kWsHeaderBytes;
  std::memcpy(p, frame.vertices().data(), pos_bytes);
  std::memcpy(p + pos_bytes, frame.faces().data(), idx_bytes);
  if (colors) std::memcpy(p + pos_bytes + idx_bytes, frame.colors().data(), col_bytes);
  return out;
}

Result<std::string> EncodeWsMeshDraco(const proto::v1::MeshFrame& frame, const WsStamps& stamps,
                                      const proto::DracoOptions& options) {
  if (frame.encoding() == proto::v1::GEOMETRY_ENCODING_DRACO) return EncodeWsMesh(frame, stamps);
  HC_RETURN_IF_ERROR(proto::ValidateMeshGeometry(frame));
  HC_ASSIGN_OR_RETURN(TriangleMesh mesh, proto::MeshFromProto(frame));
  // An empty hull (the empty stage before the actors walk in) has nothing to
  // compress, and Draco 1.5's quantizer dereferences the first position of
  // the mesh (a segfault on zero vertices): send it as an empty RAW frame,
  // which every client decodes.
  if (mesh.num_faces() == 0 || mesh.num_vertices() == 0) return EncodeWsMesh(frame, stamps);
  HC_ASSIGN_OR_RETURN(std::string draco, proto::EncodeDraco(mesh, options));
  return EncodeDracoPayload(frame, draco, static_cast<uint32_t>(mesh.num_vertices()),
                            static_cast<uint32_t>(mesh.num_faces()), mesh.has_colors(), stamps);
}

Result<std::string> EncodeJsonMesh(const proto::v1::MeshFrame& frame, const WsStamps& stamps) {
  HC_RETURN_IF_ERROR(proto::ValidateMeshGeometry(frame));
  if (frame.encoding() != proto::v1::GEOMETRY_ENCODING_RAW)
    return InvalidArgumentError("JSON encoding needs a RAW mesh frame");
  std::string out;
  out.reserve(64 + frame.vertices_size() * 12 + frame.faces_size() * 7 + frame.colors().size() * 4);
  out.append("{\"type\":\"mesh\",\"frame_id\":").append(std::to_string(frame.frame_id()));
  out.append(",\"stamps\":");
  AppendStampsJson(&out, stamps);
  out.append(",\"vertices\":[");
  for (int i = 0; i < frame.vertices_size(); ++i) {
    if (i) out.push_back(',');
    AppendNumber(&out, frame.vertices(i));
  }
  out.append("],\"faces\":[");
  for (int i = 0; i < frame.faces_size(); ++i) {
    if (i) out.push_back(',');
    out.append(std::to_string(frame.faces(i)));
  }
  out.append("],\"colors\":[");
  const std::string& c = frame.colors();
  for (size_t i = 0; i < c.size(); ++i) {
    if (i) out.push_back(',');
    out.append(std::to_string(static_cast<uint8_t>(c[i])));
  }
  out.append("]}");
  return out;
}

void PatchStamp(std::string* message, WsStamp stamp, int64_t wall_ns) {
  const size_t offset = 32 + 8 * static_cast<size_t>(stamp);
  if (message->size() >= offset + 8) Put<int64_t>(message, offset, wall_ns);
}

Result<WsMeshMessage> DecodeWsMeshHeader(std::string_view bytes) {
  HC_ASSIGN_OR_RETURN(Header h, ReadHeader(bytes, kWsMeshMagic));
  WsMeshMessage m;
  m.version = h.version;
  m.flags = h.flags;
  m.frame_id = h.frame_id;
  m.vertex_count = h.count_a;
  m.face_count = h.count_b;
  m.stamps = h.stamps;
  return m;
}

Result<WsMeshMessage> DecodeWsMesh(std::string_view bytes) {
  HC_ASSIGN_OR_RETURN(Header h, ReadHeader(bytes, kWsMeshMagic));
  HC_ASSIGN_OR_RETURN(WsMeshMessage m, DecodeWsMeshHeader(bytes));
  const std::string_view payload = bytes.substr(h.payload_offset);
  if (m.flags & kWsFlagDraco) {
    m.draco.assign(payload.data(), payload.size());
    return m;
  }
  const bool colors = m.flags & kWsFlagColors;
  const uint64_t pos_bytes = uint64_t{12} * m.vertex_count, idx_bytes = uint64_t{12} * m.face_count;
  const uint64_t col_bytes = colors ? uint64_t{3} * m.vertex_count : 0;
  if (pos_bytes + idx_bytes + Pad4(col_bytes) != payload.size())
    return DataLossError("ws mesh: " + std::to_string(m.vertex_count) + " vertices and " +
                         std::to_string(m.face_count) + " faces do not fill " + std::to_string(payload.size()) +
                         " payload bytes");
  m.positions.resize(size_t{3} * m.vertex_count);
  m.indices.resize(size_t{3} * m.face_count);
  std::memcpy(m.positions.data(), payload.data(), pos_bytes);
  std::memcpy(m.indices.data(), payload.data() + pos_bytes, idx_bytes);
  for (uint32_t idx : m.indices)
    if (idx >= m.vertex_count) return DataLossError("ws mesh: face index " + std::to_string(idx) + " out of range");
  if (colors) m.colors.assign(payload.begin() + pos_bytes + idx_bytes, payload.begin() + pos_bytes + idx_bytes + col_bytes);
  return m;
}

Result<std::string> EncodeWsTrack(const proto::v1::TrackFrame& frame, int64_t gateway_received_wall_ns) {
  HC_RETURN_IF_ERROR(proto::Validate(frame));
  WsStamps stamps = StampsFromTimes(frame.mesh_times());
  stamps[int(WsStamp::kGatewayReceived)] = gateway_received_wall_ns;
  const size_t seg_bytes = size_t{4} * frame.vertex_segments_size();
  const size_t payload = seg_bytes + size_t{8} * frame.segments_size();
  std::string out(kWsHeaderBytes + payload, '\0');
  WriteHeader(&out, kWsTrackMagic, 0, frame.frame_id(), frame.vertex_count(),
              static_cast<uint32_t>(frame.segments_size()), payload, stamps);
  char* p = out.data() + kWsHeaderBytes;
  if (seg_bytes) std::memcpy(p, frame.vertex_segments().data(), seg_bytes);
  p += seg_bytes;
  for (const auto& s : frame.segments()) {
    const uint32_t id = s.id();
    std::memcpy(p, &id, 4);
    const float r = s.reliability();
    std::memcpy(p + 4, &r, 4);
    p += 8;
  }
  return out;
}

Result<WsTrackMessage> DecodeWsTrack(std::string_view bytes) {
  HC_ASSIGN_OR_RETURN(Header h, ReadHeader(bytes, kWsTrackMagic));
  WsTrackMessage m;
  m.frame_id = h.frame_id;
  m.vertex_count = h.count_a;
  m.stamps = h.stamps;
  const std::string_view payload = bytes.substr(h.payload_offset);
  const uint64_t seg_table = uint64_t{8} * h.count_b;
  if (seg_table > payload.size() || (payload.size() - seg_table) % 4 != 0)
    return DataLossError("ws track: " + std::to_string(h.count_b) + " segments do not fit the payload");
  const size_t n = (payload.size() - seg_table) / 4;
  if (n != 0 && n != m.vertex_count) return DataLossError("ws track: vertex_segments size does not match vertex count");
  m.vertex_segments.resize(n);
  if (n) std::memcpy(m.vertex_segments.data(), payload.data(), 4 * n);
  for (uint32_t i = 0; i < h.count_b; ++i) {
    m.segment_ids.push_back(Get<uint32_t>(payload, 4 * n + 8 * i));
    m.reliabilities.push_back(Get<float>(payload, 4 * n + 8 * i + 4));
  }
  return m;
}

Result<std::string> EncodeHealthJson(const proto::v1::Health& health) {
  std::string body;
  google::protobuf::util::JsonPrintOptions options;
  options.always_print_primitive_fields = true;
  auto status = google::protobuf::util::MessageToJsonString(health, &body, options);
  if (!status.ok()) return InternalError("health to JSON: " + std::string(status.message()));
  return "{\"type\":\"health\",\"health\":" + body + "}";
}

std::string JsonEscape(std::string_view text) {
  std::string out;
  out.reserve(text.size() + 2);
  for (char c : text) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\r': out += "\\r"; break;
      case '\t': out += "\\t"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          out += buf;
        } else {
          out += c;
        }
    }
  }
  return out;
}

}  // namespace hullcast::server
