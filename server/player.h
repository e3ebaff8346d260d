// Player (issue 6): publishes a recording into the same sockets the live
// stages use (PUB bound on endpoints.mesh_pub / track_pub / health_pub, topic
// preserved, payload byte-for-byte), so downstream stages run on it
// unchanged. Topics starting with "mesh" go to the mesh socket, "track" to the
// track socket, everything else to the health socket. Real time follows the
// recorded wall_ns deltas; `fast` publishes as fast as the sockets accept.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>

#include "core/status.h"
#include "server/recording_format.h"

namespace hullcast::server {

struct PlayerOptions {
  std::string recording_dir;
  // Endpoints to bind (the config's endpoints); an empty one drops its
  // stream's records (counted in skipped).
  std::string mesh_endpoint;
  std::string track_endpoint;
  std::string health_endpoint;
  bool fast = false;  // false: real time from the recorded wall_ns
  bool loop = false;  // restart at the end until stopped
  // Records [first, last) of the recording; last = 0 means to the end.
  uint64_t first = 0, last = 0;
  // Published messages queued per subscriber. With `fast` the player waits
  // for this queue (XPUB_NODROP) instead of letting ZeroMQ drop.
  int send_hwm = 1000;
  Status Validate() const;
};

struct PlayerSummary {
  uint64_t published = 0;
  uint64_t skipped = 0;     // stream without endpoint
  uint64_t read_errors = 0; // records that failed their checksum on read (skipped)
  uint64_t loops = 0;
};

class Player {
 public:
  explicit Player(PlayerOptions options) : options_(std::move(options)) {}
  // Binds the sockets; afterwards endpoint() gives the actual addresses.
  Status Open();
  std::string endpoint(const std::string& stream) const;  // "mesh", "track", "health"
  // Publishes until the end (or, with loop, until stop). Open() first.
  Status Run(const std::atomic<bool>& stop);
  const PlayerSummary& summary() const { return summary_; }
  const RecordingSummary& recording_summary() const;

 private:
  struct Impl;
  std::shared_ptr<Impl> impl_;
  PlayerOptions options_;
  PlayerSummary summary_;
};

}  // namespace hullcast::server
