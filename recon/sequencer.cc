#include "recon/sequencer.h"

#include <algorithm>
#include <sstream>
#include <stdexcept>

#include "core/clock.h"
#include "core/log.h"
#include "proto/hull_kind.h"

namespace hullcast::recon {

Status SequencerOptions::Validate() const {
  if (reorder_window == 0) return InvalidArgumentError("sequencer: reorder_window must be at least 1");
  if (max_wait_ns < 0) return InvalidArgumentError("sequencer: max_wait must not be negative");
  if (adaptive_wait && (!(wait_factor > 0) || min_wait_ns < 0 || wait_slack_ns < 0 || span_window == 0)) {
    return InvalidArgumentError(
        "sequencer: adaptive wait needs wait_factor > 0, min_wait >= 0, wait_slack >= 0, span_window >= 1");
  }
  if (restart_gap == 0) return InvalidArgumentError("sequencer: restart_gap must be at least 1");
  return Status::Ok();
}

std::string SequencerSummary::ToString() const {
  std::ostringstream s;
  s << "received " << received << ", published " << published << " (partial " << partial << ", not closed "
    << not_closed << ", empty " << empty << "), dropped by workers " << worker_dropped << " (late notices "
    << late_notices << "), late " << late << ", duplicates " << duplicates << ", gaps " << gaps << " (known " << known_gaps << "), bad " << bad
    << ", held " << held << ", restarts " << restarts << ", hold ms mean " << hold_ms_mean << " max " << hold_ms_max
    << ", wait ms " << wait_ms;
  return s.str();
}

Sequencer::Sequencer(SequencerOptions options, std::function<int64_t()> wall_clock)
    : options_(options), wall_clock_(std::move(wall_clock)) {
  if (Status s = options_.Validate(); !s.ok()) throw std::invalid_argument(s.ToString());
  if (!wall_clock_) wall_clock_ = [] { return WallNanos(); };
}

Status Sequencer::AddMessage(std::string_view payload, int64_t now_ns, std::vector<v1::MeshFrame>* out) {
  auto frame = proto::ParseAndValidate<v1::MeshFrame>(payload);
  if (!frame.ok()) {
    ++summary_.received;
    ++summary_.bad;
    Log("recon")->debug("sequencer: bad mesh frame: {}", frame.status().ToString());
    Poll(now_ns, out);
    return frame.status();
  }
  Add(std::move(frame).value(), now_ns, out);
  return Status::Ok();
}

int64_t Sequencer::WaitNs() const {
  if (!options_.adaptive_wait || spans_.empty()) return options_.max_wait_ns;
  const int64_t longest = *std::max_element(spans_.begin(), spans_.end());
  const auto wait = options_.wait_slack_ns + static_cast<int64_t>(options_.wait_factor * static_cast<double>(longest));
  return std::clamp<int64_t>(wait, std::min(options_.min_wait_ns, options_.max_wait_ns), options_.max_wait_ns);
}

void Sequencer::NoteSpan(const v1::MeshFrame& frame) {
  const int64_t assembled = frame.times().assembled_wall_ns(), end = frame.times().recon_end_wall_ns();
  if (assembled <= 0 || end < assembled) return;
  spans_.push_back(end - assembled);
  while (spans_.size() > options_.span_window) spans_.pop_front();
  summary_.wait_ms = WaitNs() * 1e-6;
}

Status Sequencer::AddDropNoticeMessage(std::string_view payload, int64_t now_ns, std::vector<v1::MeshFrame>* out) {
  auto notice = proto::ParseAndValidate<v1::MeshFrame>(payload);
  if (notice.ok() && !proto::IsEmptyHull(*notice)) {
    notice = InvalidArgumentError("drop notice for frame " + std::to_string(notice->frame_id()) + " carries geometry");
  }
  if (!notice.ok()) {
    ++summary_.bad;
    Log("recon")->debug("sequencer: bad drop notice: {}", notice.status().ToString());
    Poll(now_ns, out);
    return notice.status();
  }
  AddDropped(*notice, now_ns, out);
  return Status::Ok();
}

void Sequencer::AddDropped(const v1::MeshFrame& notice, int64_t now_ns, std::vector<v1::MeshFrame>* out) {
  // Only what the order needs: id, the assembler's previous frame, the
  // assembled time (the wait rule, should the notice itself wait for a gap).
  // No NoteSpan: a dropped frame's time in the pool (stale: it waited too
  // long) says nothing about how long a frame still coming may take.
  v1::MeshFrame marker;
  marker.set_frame_id(notice.frame_id());
  if (notice.has_previous_assembled_frame_id()) marker.set_previous_assembled_frame_id(notice.previous_assembled_frame_id());
  marker.mutable_times()->set_assembled_wall_ns(notice.times().assembled_wall_ns());
  Insert(std::move(marker), true, now_ns, out);
}

void Sequencer::Add(v1::MeshFrame frame, int64_t now_ns, std::vector<v1::MeshFrame>* out) {
  ++summary_.received;
  NoteSpan(frame);
  Insert(std::move(frame), false, now_ns, out);
}

void Sequencer::Insert(v1::MeshFrame frame, bool dropped, int64_t now_ns, std::vector<v1::MeshFrame>* out) {
  const uint64_t id = frame.frame_id();
  if (last_ && id + options_.restart_gap < *last_) {
    ++summary_.restarts;
    Log("recon")->info("sequencer: frame id {} after {}: trigger count restarted", id, *last_);
    Flush(now_ns, out);
    last_.reset();
    last_published_.reset();
  }
  if (last_ && id <= *last_) {
    if (dropped) {
      ++summary_.late_notices;  // the wait already gave up on it (counted as a gap then)
    } else if (id == *last_) {
      ++summary_.duplicates;
    } else {
      ++summary_.late;
      Log("recon")->debug("sequencer: frame {} arrived after frame {} was published: dropped", id, *last_);
    }
    Poll(now_ns, out);
    return;
  }
  if (held_.count(id)) {
    ++summary_.duplicates;
    Poll(now_ns, out);
    return;
  }
  // The assembled time on the now_ns clock: now − (wall now − assembled wall).
  int64_t wait_from = now_ns;
  const int64_t assembled = frame.times().assembled_wall_ns();
  if (options_.adaptive_wait && assembled > 0) {
    const int64_t age = wall_clock_() - assembled;
    if (age >= 0 && age <= options_.max_wait_ns) wait_from = now_ns - age;
  }
  std::optional<uint64_t> previous;
  // A previous id not below this one is not from the same sequence (a
  // restarted assembler's old frame): ignored, the wait rule decides.
  if (frame.has_previous_assembled_frame_id() && frame.previous_assembled_frame_id() < id) {
    previous = frame.previous_assembled_frame_id();
  }
  held_.emplace(id, Held{std::move(frame), now_ns, wait_from, previous, dropped});
  Poll(now_ns, out);
}

void Sequencer::Release(int64_t now_ns, std::vector<v1::MeshFrame>* out) {
  auto it = held_.begin();
  const uint64_t id = it->first;
  if (last_ && id > *last_ + 1) {
    summary_.gaps += id - *last_ - 1;
    const Held& head = it->second;
    if (head.previous_assembled && *head.previous_assembled <= *last_) summary_.known_gaps += id - *last_ - 1;
  }
  Held h = std::move(it->second);
  held_.erase(it);
  last_ = id;
  if (h.dropped) {
    // Settled without publishing: the frames behind it need not wait for it.
    ++summary_.worker_dropped;
    return;
  }
  // The gap notice for clients; the assembler's view is internal to recon.
  h.frame.clear_previous_assembled_frame_id();
  if (last_published_) {
    h.frame.set_previous_frame_id(*last_published_);
  } else {
    h.frame.clear_previous_frame_id();
  }
  last_published_ = id;
  const double ms = (now_ns - h.arrived_ns) * 1e-6;
  hold_ms_sum_ += ms;
  ++summary_.published;
  summary_.hold_ms_mean = hold_ms_sum_ / static_cast<double>(summary_.published);
  summary_.hold_ms_max = std::max(summary_.hold_ms_max, ms);
  if (h.frame.stats().partial()) ++summary_.partial;
  switch (proto::ClassifyHull(h.frame)) {
    case proto::HullKind::kEmpty: ++summary_.empty; break;
    case proto::HullKind::kNotClosed: ++summary_.not_closed; break;
    case proto::HullKind::kClosed: break;
  }
  h.frame.mutable_times()->set_published_wall_ns(wall_clock_());
  out->push_back(std::move(h.frame));
}

void Sequencer::Poll(int64_t now_ns, std::vector<v1::MeshFrame>* out) {
  while (!held_.empty()) {
    const auto& [id, head] = *held_.begin();
    const bool successor = NothingMissingBefore(id, head);
    const bool window_full = held_.size() > options_.reorder_window;
    const bool waited = now_ns - head.wait_from_ns >= WaitNs();
    if (!successor && !window_full && !waited) break;
    Release(now_ns, out);
  }
  summary_.held = held_.size();
}

bool Sequencer::NothingMissingBefore(uint64_t id, const Held& head) const {
  if (!last_) return false;  // an earlier frame may still come (start-up)
  if (id == *last_ + 1) return true;
  // Every id between the last published one and this frame was dropped by
  // the assembler: nothing to wait for.
  return head.previous_assembled && *head.previous_assembled <= *last_;
}

std::optional<int64_t> Sequencer::NextDeadline() const {
  if (held_.empty()) return std::nullopt;
  // Only the head's wait matters: everything behind it is released after it.
  return held_.begin()->second.wait_from_ns + WaitNs();
}

void Sequencer::Flush(int64_t now_ns, std::vector<v1::MeshFrame>* out) {
  while (!held_.empty()) Release(now_ns, out);
  summary_.held = 0;
}

}  // namespace hullcast::recon
