#include "server/recorder.h"

#include <google/protobuf/io/coded_stream.h>
#include <google/protobuf/wire_format_lite.h>

#include <zmq.hpp>

#include "core/clock.h"
#include "core/log.h"
#include "core/transport.h"

namespace hullcast::server {

Status RecorderOptions::Validate() const {
  if (mesh_endpoint.empty() && track_endpoint.empty() && health_endpoint.empty())
    return InvalidArgumentError("recorder: no stream endpoint set");
  if (out_dir.empty()) return InvalidArgumentError("recorder: out_dir is empty");
  if (recv_hwm <= 0) return InvalidArgumentError("recorder: recv_hwm must be > 0");
  return writer.Validate();
}

Result<uint64_t> FrameIdOf(std::string_view topic, std::string_view payload) {
  if (topic.rfind("mesh", 0) != 0 && topic.rfind("track", 0) != 0) return uint64_t{0};
  // MeshFrame and TrackFrame both carry `uint64 frame_id = 2`. Reading the
  // field off the wire skips parsing a whole mesh just for its id.
  using google::protobuf::internal::WireFormatLite;
  google::protobuf::io::CodedInputStream in(reinterpret_cast<const uint8_t*>(payload.data()),
                                            static_cast<int>(payload.size()));
  while (true) {
    const uint32_t tag = in.ReadTag();
    if (tag == 0) return in.ConsumedEntireMessage() ? Result<uint64_t>(uint64_t{0}) : DataLossError("bad payload");
    if (WireFormatLite::GetTagFieldNumber(tag) == 2 &&
        WireFormatLite::GetTagWireType(tag) == WireFormatLite::WIRETYPE_VARINT) {
      uint64_t id = 0;
      if (!in.ReadVarint64(&id)) return DataLossError("truncated frame_id");
      return id;
    }
    if (!WireFormatLite::SkipField(&in, tag)) return DataLossError("bad payload field");
  }
}

Status Recorder::Run(const std::atomic<bool>& stop, double max_seconds) {
  HC_RETURN_IF_ERROR(options_.Validate());
  auto log = Log("server");
  transport::SocketOptions so;
  so.recv_hwm = options_.recv_hwm;
  struct Stream {
    const char* name;
    zmq::socket_t socket;
    uint64_t* counter;
  };
  std::vector<Stream> streams;
  auto add = [&](const char* name, const std::string& spec, uint64_t* counter) -> Status {
    if (spec.empty()) return Status::Ok();
    HC_ASSIGN_OR_RETURN(transport::Endpoint ep, transport::Endpoint::Parse(spec, transport::Attach::kConnect));
    ep.attach = transport::Attach::kConnect;  // the producer binds; a recorder never does
    HC_ASSIGN_OR_RETURN(zmq::socket_t s, transport::MakeSocket(zmq::socket_type::sub, ep, so));
    streams.push_back({name, std::move(s), counter});
    return Status::Ok();
  };
  HC_RETURN_IF_ERROR(add("mesh", options_.mesh_endpoint, &summary_.mesh));
  HC_RETURN_IF_ERROR(add("track", options_.track_endpoint, &summary_.track));
  HC_RETURN_IF_ERROR(add("health", options_.health_endpoint, &summary_.health));
  HC_ASSIGN_OR_RETURN(RecordWriter writer, RecordWriter::Create(options_.out_dir, options_.writer));
  log->info("recording {} stream(s) into {}", streams.size(), options_.out_dir);

  const int64_t end = max_seconds > 0 ? MonotonicNanos() + static_cast<int64_t>(max_seconds * 1e9) : 0;
  std::vector<zmq::pollitem_t> items;
  for (auto& s : streams) items.push_back({s.socket.handle(), 0, ZMQ_POLLIN, 0});
  Status result = Status::Ok();
  while (!stop.load() && (end == 0 || MonotonicNanos() < end)) {
    try {
      zmq::poll(items.data(), items.size(), std::chrono::milliseconds(50));
    } catch (const zmq::error_t& e) {
      if (e.num() == EINTR) continue;
      result = UnavailableError(std::string("poll: ") + e.what());
      break;
    }
    for (size_t i = 0; i < streams.size() && result.ok(); ++i) {
      if (!(items[i].revents & ZMQ_POLLIN)) continue;
      // Drain what is queued on this stream (bounded so one busy stream
      // cannot starve the stop check).
      for (int n = 0; n < 1000 && result.ok(); ++n) {
        Result<std::optional<transport::Received>> r = transport::TryReceive(streams[i].socket);
        if (!r.ok()) {
          if (r.status().code() == StatusCode::kDataLoss) {
            ++summary_.malformed;
            continue;
          }
          result = r.status();
          break;
        }
        if (!r->has_value()) break;
        const transport::Received& m = **r;
        const int64_t wall = WallNanos();
        Result<uint64_t> id = FrameIdOf(m.topic, m.bytes());
        if (!id.ok()) ++summary_.unparsed_frame_ids;
        Status w = writer.Append(m.topic, id.value_or(0), wall, m.bytes());
        if (!w.ok()) {
          ++summary_.write_errors;
          result = w;
          break;
        }
        ++*streams[i].counter;
        recorded_.fetch_add(1);
      }
    }
    if (!result.ok()) break;
  }
  summary_.recorded = writer.records();
  summary_.bytes = writer.bytes();
  Status c = writer.Close();
  log->info("recording {} closed: {} messages ({} mesh, {} track, {} health), {} bytes, {} malformed", options_.out_dir,
            summary_.recorded, summary_.mesh, summary_.track, summary_.health, summary_.bytes, summary_.malformed);
  return result.ok() ? c : result;
}

}  // namespace hullcast::server
