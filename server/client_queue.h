// Bounded per-client send queue with drop-oldest (issue 6: "each client has a
// bounded queue; a slow client drops frames (counted), it never delays
// others"). The gateway encodes each frame once and shares the bytes between
// clients (shared_ptr), so a queue entry costs a pointer, not a copy.
//
// Why drop the oldest: a live viewer wants the newest mesh; an old one is
// worthless once a newer frame exists (same policy as core/transport.h's
// LiveReceiver). Health/text messages use the same queue; they are small and
// superseded by the next report just like frames.
//
// Not thread-safe: each WebSocket session touches its queue only on its own
// strand.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <memory>
#include <string>

namespace hullcast::server {

struct OutgoingMessage {
  std::shared_ptr<const std::string> bytes;
  bool binary = true;
  uint64_t frame_id = 0;
  int64_t enqueued_mono_ns = 0;  // when the gateway queued it (queue-wait metric)
};

class BoundedClientQueue {
 public:
  // capacity >= 1 (a capacity of 0 would drop everything; clamped to 1).
  explicit BoundedClientQueue(size_t capacity) : capacity_(capacity == 0 ? 1 : capacity) {}

  // Appends; at capacity the oldest queued message is discarded and counted.
  // Returns true when something was dropped.
  bool Push(OutgoingMessage message) {
    bool dropped = false;
    if (queue_.size() >= capacity_) {
      queue_.pop_front();
      ++dropped_;
      dropped = true;
    }
    queue_.push_back(std::move(message));
    ++pushed_;
    if (queue_.size() > max_depth_) max_depth_ = queue_.size();
    return dropped;
  }
  bool empty() const { return queue_.empty(); }
  size_t size() const { return queue_.size(); }
  const OutgoingMessage& front() const { return queue_.front(); }
  OutgoingMessage Pop() {
    OutgoingMessage m = std::move(queue_.front());
    queue_.pop_front();
    return m;
  }

  size_t capacity() const { return capacity_; }
  uint64_t pushed() const { return pushed_; }
  uint64_t dropped() const { return dropped_; }
  size_t max_depth() const { return max_depth_; }

 private:
  size_t capacity_;
  std::deque<OutgoingMessage> queue_;
  uint64_t pushed_ = 0;
  uint64_t dropped_ = 0;
  size_t max_depth_ = 0;
};

}  // namespace hullcast::server
