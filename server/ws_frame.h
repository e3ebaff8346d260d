// Browser wire format of the gateway (issue 6): one binary WebSocket message
// per mesh frame, one per track frame, JSON text for health. Shared by the
// gateway (encoder), the viewer (server/web/wire.js decodes the same layout),
// tests and the bench (decoder).
//
// Binary mesh message, little-endian, every section 4-byte aligned so the
// browser views positions/indices as Float32Array/Uint32Array without copying:
//
//   offset size  field
//   0      4     magic "HCMF"
//   4      2     version (kWsVersion = 1)
//   6      2     flags: bit0 Draco payload, bit1 has colours, bit2 partial
//   8      8     frame id (trigger count)
//   16     4     vertex count V
//   20     4     face count F
//   24     4     payload bytes (everything after the header)
//   28     4     number of timestamps T (= kWsStampCount; readers skip extra ones)
//   32     8*T   int64 wall-clock ns per WsStamp (0 = unknown)
//   H = 32 + 8T
//   RAW:   float32 xyz * V | uint32 abc * F | uint8 rgb * V (only with bit1),
//          padded with zeros to a multiple of 4
//   DRACO: the Draco bytes (proto/draco_codec.h, sequential coder: vertex
//          order kept so TrackFrame segment ids still apply), padded to 4
//
// Track message ("HCTF"): magic, version, flags 0, frame id, vertex count,
// segment count S, payload bytes, T, stamps (same header shape), then
// uint32 primary segment id per vertex (kNoSegment when unassigned; may be
// empty), then per segment uint32 id + float32 reliability.
//
// Why a custom header and not the protobuf bytes: a browser would need a
// protobuf runtime and one more copy per array; this layout is a handful of
// DataView reads plus typed-array views on the same ArrayBuffer.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "core/status.h"
#include "proto/draco_codec.h"
#include "proto/messages.h"

namespace hullcast::server {

inline constexpr char kWsMeshMagic[4] = {'H', 'C', 'M', 'F'};
inline constexpr char kWsTrackMagic[4] = {'H', 'C', 'T', 'F'};
inline constexpr uint16_t kWsVersion = 1;
inline constexpr uint16_t kWsFlagDraco = 1u << 0;
inline constexpr uint16_t kWsFlagColors = 1u << 1;
inline constexpr uint16_t kWsFlagPartial = 1u << 2;

// Per-stage wall-clock timestamps carried to the browser, in pipeline order.
// The first six are MeshFrame.times; the gateway adds when it received the
// frame from ZeroMQ and when it handed the encoded frame to the clients.
enum class WsStamp : int {
  kTrigger = 0,
  kCapture,
  kAssembled,
  kReconStart,
  kReconEnd,
  kPublished,
  kGatewayReceived,
  kGatewaySent,
  kCount
};
inline constexpr int kWsStampCount = static_cast<int>(WsStamp::kCount);
inline constexpr size_t kWsHeaderBytes = 32 + 8 * kWsStampCount;
using WsStamps = std::array<int64_t, kWsStampCount>;
const char* WsStampName(WsStamp stamp);  // "trigger", "capture", ..., "gateway_sent"

// How a client wants mesh frames; chosen per WebSocket by `?encoding=`.
enum class WsEncoding { kRaw, kDraco, kJson };
const char* WsEncodingName(WsEncoding encoding);
Result<WsEncoding> ParseWsEncoding(std::string_view name);  // "raw" | "draco" | "json"

// The first six stamps from MeshFrame.times, the gateway ones 0.
WsStamps StampsFromTimes(const proto::v1::StageTimes& times);

// RAW MeshFrame → binary message; a DRACO frame is passed through as its
// payload (no decode). InvalidArgument when the arrays are inconsistent
// (ValidateMeshGeometry), so a bad frame never reaches a browser.
Result<std::string> EncodeWsMesh(const proto::v1::MeshFrame& frame, const WsStamps& stamps);
// Draco-compresses a RAW frame (or passes a DRACO one through).
Result<std::string> EncodeWsMeshDraco(const proto::v1::MeshFrame& frame, const WsStamps& stamps,
                                      const proto::DracoOptions& options = {});
// Text baseline for clients without binary parsing (and the bench's
// baseline): {"type":"mesh","frame_id":..,"stamps":{..},"vertices":[..],
// "faces":[..],"colors":[..]}. Positions printed with 9 significant digits
// (round-trips a float).
Result<std::string> EncodeJsonMesh(const proto::v1::MeshFrame& frame, const WsStamps& stamps);

// Rewrites the kGatewaySent stamp of an encoded binary message in place (the
// same encoded bytes go to every client; the stamp is the fan-out time).
void PatchStamp(std::string* message, WsStamp stamp, int64_t wall_ns);

// Decoded view of a binary mesh message (tests, bench, native tools).
struct WsMeshMessage {
  uint16_t version = 0;
  uint16_t flags = 0;
  uint64_t frame_id = 0;
  uint32_t vertex_count = 0;
  uint32_t face_count = 0;
  WsStamps stamps{};
  std::vector<float> positions;   // RAW: 3 per vertex
  std::vector<uint32_t> indices;  // RAW: 3 per face
  std::vector<uint8_t> colors;    // RAW with colours: 3 per vertex
  std::string draco;              // DRACO payload
};
// DataLoss on a short, mis-tagged or inconsistent message; never reads out
// of bounds (fuzzed in tests/unit/server/ws_frame_test.cc).
Result<WsMeshMessage> DecodeWsMesh(std::string_view bytes);
// Only the header fields (no payload copy); used by latency measurements.
Result<WsMeshMessage> DecodeWsMeshHeader(std::string_view bytes);

Result<std::string> EncodeWsTrack(const proto::v1::TrackFrame& frame, int64_t gateway_received_wall_ns);

struct WsTrackMessage {
  uint64_t frame_id = 0;
  uint32_t vertex_count = 0;
  WsStamps stamps{};
  std::vector<uint32_t> vertex_segments;
  std::vector<uint32_t> segment_ids;
  std::vector<float> reliabilities;
};
Result<WsTrackMessage> DecodeWsTrack(std::string_view bytes);

// Health → JSON text message: the protobuf JSON mapping of the message inside
// {"type":"health","health":{...}} (lowerCamelCase field names).
Result<std::string> EncodeHealthJson(const proto::v1::Health& health);

// Minimal JSON string escaping for the hand-written JSON of the gateway.
std::string JsonEscape(std::string_view text);

}  // namespace hullcast::server
