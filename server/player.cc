#include "server/player.h"

#include <memory>
#include <optional>
#include <thread>

#include <zmq.hpp>

#include "core/clock.h"
#include "core/log.h"
#include "core/transport.h"

namespace hullcast::server {

Status PlayerOptions::Validate() const {
  if (recording_dir.empty()) return InvalidArgumentError("player: recording_dir is empty");
  if (mesh_endpoint.empty() && track_endpoint.empty() && health_endpoint.empty())
    return InvalidArgumentError("player: no stream endpoint set");
  if (last != 0 && last < first) return InvalidArgumentError("player: last < first");
  if (send_hwm <= 0) return InvalidArgumentError("player: send_hwm must be > 0");
  return Status::Ok();
}

struct Player::Impl {
  std::optional<RecordingReader> reader;
  std::optional<zmq::socket_t> mesh, track, health;
};

Status Player::Open() {
  HC_RETURN_IF_ERROR(options_.Validate());
  auto impl = std::make_shared<Impl>();
  HC_ASSIGN_OR_RETURN(RecordingReader reader, RecordingReader::Open(options_.recording_dir));
  impl->reader = std::move(reader);
  transport::SocketOptions so;
  so.send_hwm = options_.send_hwm;
  // Fast playback must not lose messages at the HWM: refuse and wait instead.
  so.pub_nodrop = options_.fast;
  so.send_timeout = std::chrono::milliseconds(100);
  auto bind = [&](const std::string& spec, std::optional<zmq::socket_t>* out) -> Status {
    if (spec.empty()) return Status::Ok();
    HC_ASSIGN_OR_RETURN(transport::Endpoint ep, transport::Endpoint::Parse(spec, transport::Attach::kBind));
    ep.attach = transport::Attach::kBind;  // the player stands in for the publishing stage
    HC_ASSIGN_OR_RETURN(zmq::socket_t s, transport::MakeSocket(zmq::socket_type::pub, ep, so));
    out->emplace(std::move(s));
    return Status::Ok();
  };
  HC_RETURN_IF_ERROR(bind(options_.mesh_endpoint, &impl->mesh));
  HC_RETURN_IF_ERROR(bind(options_.track_endpoint, &impl->track));
  HC_RETURN_IF_ERROR(bind(options_.health_endpoint, &impl->health));
  impl_ = std::move(impl);
  return Status::Ok();
}

std::string Player::endpoint(const std::string& stream) const {
  if (!impl_) return {};
  const std::optional<zmq::socket_t>* s = stream == "mesh" ? &impl_->mesh : stream == "track" ? &impl_->track : &impl_->health;
  return s->has_value() ? transport::LastEndpoint(**s) : std::string();
}

const RecordingSummary& Player::recording_summary() const {
  static const RecordingSummary kEmpty;
  return impl_ && impl_->reader ? impl_->reader->summary() : kEmpty;
}

Status Player::Run(const std::atomic<bool>& stop) {
  if (!impl_) return FailedPreconditionError("player: Open() first");
  const RecordingReader& reader = *impl_->reader;
  const uint64_t last = options_.last == 0 ? reader.size() : std::min<uint64_t>(options_.last, reader.size());
  auto log = Log("server");
  log->info("playing {} records of {} ({})", last > options_.first ? last - options_.first : 0, options_.recording_dir,
            options_.fast ? "fast" : "real time");
  do {
    const int64_t start_mono = MonotonicNanos();
    int64_t first_wall = 0;
    bool have_first = false;  // the first record actually published sets the time origin
    for (uint64_t i = options_.first; i < last && !stop.load(); ++i) {
      Result<Record> rec = reader.Read(i);
      if (!rec.ok()) {
        ++summary_.read_errors;
        log->warn("play: {}", rec.status().ToString());
        continue;
      }
      std::optional<zmq::socket_t>* sock = rec->topic.rfind("mesh", 0) == 0    ? &impl_->mesh
                                           : rec->topic.rfind("track", 0) == 0 ? &impl_->track
                                                                                : &impl_->health;
      if (!sock->has_value()) {
        ++summary_.skipped;
        continue;
      }
      if (!have_first) {
        first_wall = rec->wall_ns;
        have_first = true;
      }
      if (!options_.fast) {
        // Real time: the record is due at its wall_ns offset from the first.
        const int64_t due = start_mono + (rec->wall_ns - first_wall);
        while (!stop.load()) {
          const int64_t wait = due - MonotonicNanos();
          if (wait <= 0) break;
          // Sleep until the record is due, in slices of at most 50 ms so a stop
          // request is seen promptly.
          std::this_thread::sleep_for(std::chrono::nanoseconds(std::min<int64_t>(wait, 50'000'000)));
        }
      }
      while (true) {
        Status s = transport::SendBytes(**sock, rec->topic, rec->payload);
        if (s.ok()) break;
        // Unavailable: a subscriber's queue is full (fast mode, NODROP); retry
        // until it drains or we are stopped.
        if (s.code() != StatusCode::kUnavailable) return s;
        if (stop.load()) return Status::Ok();
      }
      ++summary_.published;
    }
    if (options_.loop) ++summary_.loops;
  } while (options_.loop && !stop.load());
  log->info("played {} messages ({} skipped, {} unreadable)", summary_.published, summary_.skipped, summary_.read_errors);
  return Status::Ok();
}

}  // namespace hullcast::server
