#include "recon/assembler.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <unordered_set>

#include "core/clock.h"
#include "core/log.h"

namespace hullcast::recon {

Status AssemblerOptions::Validate() const {
  if (expected_camera_ids.empty()) return InvalidArgumentError("assembler: expected_camera_ids is empty");
  std::unordered_set<std::string> seen;
  for (const auto& id : expected_camera_ids) {
    if (id.empty()) return InvalidArgumentError("assembler: an expected camera id is empty");
    if (!seen.insert(id).second) return InvalidArgumentError("assembler: duplicate expected camera id '" + id + "'");
  }
  if (min_cameras > expected_camera_ids.size()) {
    return InvalidArgumentError("assembler: min_cameras " + std::to_string(min_cameras) + " exceeds the " +
                                std::to_string(expected_camera_ids.size()) + " expected cameras");
  }
  if (deadline_ns <= 0) return InvalidArgumentError("assembler: deadline must be positive");
  if (adaptive_window > 0) {
    if (!(adaptive_quantile > 0 && adaptive_quantile <= 1)) {
      return InvalidArgumentError("assembler: adaptive_quantile must be in (0, 1]");
    }
    if (!(adaptive_factor >= 1)) return InvalidArgumentError("assembler: adaptive_factor must be at least 1");
    if (adaptive_slack_ns < 0 || adaptive_min_ns <= 0) {
      return InvalidArgumentError("assembler: adaptive slack must not be negative and the minimum must be positive");
    }
    if (adaptive_min_samples == 0 || adaptive_min_samples > adaptive_window) {
      return InvalidArgumentError("assembler: adaptive_min_samples must be in 1..adaptive_window");
    }
  }
  if (max_frames_in_flight == 0) return InvalidArgumentError("assembler: max_frames_in_flight must be at least 1");
  if (history == 0) return InvalidArgumentError("assembler: history must be at least 1");
  if (restart_gap == 0) return InvalidArgumentError("assembler: restart_gap must be at least 1");
  return Status::Ok();
}

std::string AssemblerSummary::ToString() const {
  std::ostringstream s;
  s << "received " << received << ", views " << views << ", complete " << complete << ", partial " << partial
    << " (missing views " << missing_views << "), dropped " << dropped << ", evicted " << evicted << ", late " << late
    << ", duplicates " << duplicates << ", bad " << bad() << " (corrupt " << corrupt << ", schema " << schema_mismatch
    << ", invalid " << invalid << ", unknown camera " << unknown_camera << ", topic " << topic_mismatch
    << "), in flight " << in_flight << ", restarts " << restarts << ", settled early " << settled
    << ", closed in order " << closed_in_order
    << ", assembly ms mean " << assembly_ms_mean
    << " max " << assembly_ms_max << ", deadline ms " << deadline_ms;
  return s.str();
}

Assembler::Assembler(AssemblerOptions options, std::function<int64_t()> wall_clock)
    : options_(std::move(options)), wall_clock_(std::move(wall_clock)) {
  if (Status s = options_.Validate(); !s.ok()) throw std::invalid_argument(s.ToString());
  if (!wall_clock_) wall_clock_ = [] { return WallNanos(); };
  for (size_t i = 0; i < options_.expected_camera_ids.size(); ++i) index_of_[options_.expected_camera_ids[i]] = i;
  streams_.resize(options_.expected_camera_ids.size());
  current_deadline_ns_ = options_.deadline_ns;
  summary_.deadline_ms = current_deadline_ns_ * 1e-6;
}

int64_t Assembler::CurrentDeadline() const { return current_deadline_ns_; }

void Assembler::RecordSpread(uint64_t frame_id, int64_t first_ns, int64_t last_ns) {
  if (options_.adaptive_window == 0) return;
  spreads_.push_back({frame_id, first_ns, std::max<int64_t>(0, last_ns - first_ns)});
  while (spreads_.size() > options_.adaptive_window) spreads_.pop_front();
  if (spreads_.size() < options_.adaptive_min_samples) return;
  std::vector<int64_t> v;
  v.reserve(spreads_.size());
  for (const auto& s : spreads_) v.push_back(s.spread_ns);
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(std::ceil(options_.adaptive_quantile * v.size())) - 1);
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  const double want = options_.adaptive_factor * static_cast<double>(v[k]) + static_cast<double>(options_.adaptive_slack_ns);
  current_deadline_ns_ = std::clamp(static_cast<int64_t>(want), std::min(options_.adaptive_min_ns, options_.deadline_ns),
                                    options_.deadline_ns);
  summary_.deadline_ms = current_deadline_ns_ * 1e-6;
}

void Assembler::RecordLateView(uint64_t frame_id, int64_t now_ns) {
  // Newest first: a late view is for a recent frame.
  for (auto it = spreads_.rbegin(); it != spreads_.rend(); ++it) {
    if (it->frame_id == frame_id) {
      it->spread_ns = std::max(it->spread_ns, now_ns - it->first_ns);
      return;
    }
  }
}

bool Assembler::GivenUp(const OpenFrame& f, size_t cam) const {
  if (f.given_up[cam]) return true;
  const CameraStream& stream = streams_[cam];
  if (!stream.seen) return false;  // not heard of yet (start-up): the deadline decides
  if (options_.camera_streams_in_order && stream.last_frame_id > f.frame_id) return true;
  return options_.absent_after_frames > 0 && f.frame_id >= stream.last_frame_id + options_.absent_after_frames;
}

bool Assembler::Settled(const OpenFrame& f) const {
  for (size_t i = 0; i < f.views.size(); ++i) {
    if (!f.views[i] && !GivenUp(f, i)) return false;
  }
  return true;
}

void Assembler::CloseSettled(int64_t now_ns, std::vector<v1::ViewSet>* out) {
  // The newest settled frame closes every frame below it too (id order).
  for (auto it = open_.rbegin(); it != open_.rend(); ++it) {
    if (Settled(it->second)) {
      Close(std::prev(it.base()), now_ns, /*evicted=*/false, out);
      break;
    }
  }
  summary_.in_flight = open_.size();
}

Status Assembler::AddMessage(std::string_view topic, std::string_view payload, int64_t now_ns,
                             std::vector<v1::ViewSet>* out) {
  ++summary_.received;
  v1::SilhouetteFrame view;
  if (Status s = proto::ParseInto(payload, &view); !s.ok()) {
    ++summary_.corrupt;
    Log("recon")->debug("assembler: corrupt message on topic '{}': {}", topic, s.ToString());
    return s;
  }
  if (Status s = proto::CheckSchemaVersion(view); !s.ok()) {
    ++summary_.schema_mismatch;
    Log("recon")->debug("assembler: {}", s.ToString());
    return s;
  }
  if (!topic.empty() && topic != view.camera_id()) {
    ++summary_.topic_mismatch;
    Status s = InvalidArgumentError("topic '" + std::string(topic) + "' carries camera '" + view.camera_id() + "'");
    Log("recon")->debug("assembler: {}", s.ToString());
    return s;
  }
  return AddParsed(std::move(view), now_ns, out);
}

bool Assembler::IsFinished(uint64_t frame_id) const {
  if (finished_.count(frame_id)) return true;
  // At or below an id that fell out of the history: finished long ago
  // (frame ids grow; frames may finish out of order, hence the maximum).
  return forgotten_max_ && frame_id <= *forgotten_max_;
}

void Assembler::Remember(uint64_t frame_id) {
  if (finished_.insert(frame_id).second) {
    finished_order_.push_back(frame_id);
    while (finished_order_.size() > options_.history) {
      const uint64_t old = finished_order_.front();
      if (!forgotten_max_ || old > *forgotten_max_) forgotten_max_ = old;
      finished_.erase(old);
      finished_order_.pop_front();
    }
  }
  if (!newest_finished_ || frame_id > *newest_finished_) newest_finished_ = frame_id;
}

Status Assembler::AddView(v1::SilhouetteFrame view, int64_t now_ns, std::vector<v1::ViewSet>* out) {
  ++summary_.received;
  return AddParsed(std::move(view), now_ns, out);
}

Status Assembler::AddParsed(v1::SilhouetteFrame view, int64_t now_ns, std::vector<v1::ViewSet>* out) {
  if (Status s = proto::Validate(view); !s.ok()) {
    if (view.schema_version() != proto::kSchemaVersion) {
      ++summary_.schema_mismatch;
    } else {
      ++summary_.invalid;
    }
    Log("recon")->debug("assembler: invalid view from '{}': {}", view.camera_id(), s.ToString());
    return s;
  }
  auto idx = index_of_.find(view.camera_id());
  if (idx == index_of_.end()) {
    ++summary_.unknown_camera;
    Status s = InvalidArgumentError("unknown camera '" + view.camera_id() + "'");
    Log("recon")->debug("assembler: {}", s.ToString());
    return s;
  }
  Poll(now_ns, out);  // close what expired before this view arrived
  const uint64_t id = view.frame_id();
  if (newest_finished_ && id + options_.restart_gap < *newest_finished_ && !open_.count(id)) {
    // The cameras restarted their trigger count: forget the old ids so the
    // new sequence is not taken for late views.
    ++summary_.restarts;
    Log("recon")->info("assembler: frame id {} after {}: trigger count restarted", id, *newest_finished_);
    Flush(now_ns, out);
    last_emitted_.reset();  // a new sequence: its first frame has no predecessor
    finished_.clear();
    finished_order_.clear();
    newest_finished_.reset();
    forgotten_max_.reset();
    spreads_.clear();  // ids of the old sequence would match new frames' late views
    for (auto& c : streams_) c.seen = false;
  }
  // The camera's stream: a view with dropped_before > 0 says the frames since
  // its previous view are not coming from it (capture publishes a camera's
  // views in frame order, capture/capture_daemon.cc).
  const size_t cam = idx->second;
  CameraStream& stream = streams_[cam];
  if (view.dropped_before() > 0) {
    for (auto& [open_id, f] : open_) {
      if (open_id < id && (!stream.seen || open_id > stream.last_frame_id) && !f.views[cam]) f.given_up[cam] = true;
    }
  }
  stream.last_frame_id = stream.seen ? std::max(stream.last_frame_id, id) : id;
  stream.seen = true;
  auto it = open_.find(id);
  if (it == open_.end() && IsFinished(id)) {
    ++summary_.late;
    RecordLateView(id, now_ns);
    Log("recon")->debug("assembler: late view of frame {} from '{}'", id, view.camera_id());
    return Status::Ok();
  }
  if (it == open_.end()) {
    if (open_.size() >= options_.max_frames_in_flight) {
      Close(open_.begin(), now_ns, /*evicted=*/true, out);
    }
    OpenFrame f;
    f.frame_id = id;
    f.first_ns = now_ns;
    f.deadline_ns = now_ns + current_deadline_ns_;
    f.views.resize(options_.expected_camera_ids.size());
    f.given_up.assign(options_.expected_camera_ids.size(), false);
    it = open_.emplace(id, std::move(f)).first;
  }
  OpenFrame& f = it->second;
  auto& slot = f.views[cam];
  if (slot) {
    ++summary_.duplicates;
    Log("recon")->debug("assembler: duplicate view of frame {} from '{}'", id, view.camera_id());
    CloseSettled(now_ns, out);
    return Status::Ok();
  }
  slot = std::move(view);
  f.given_up[cam] = false;
  f.last_ns = now_ns;
  ++f.count;
  ++summary_.views;
  // Closes this frame when complete, and what this view settles (its camera
  // gave earlier frames up).
  CloseSettled(now_ns, out);
  return Status::Ok();
}

void Assembler::Poll(int64_t now_ns, std::vector<v1::ViewSet>* out) {
  // Deadlines grow with frame ids in practice but not necessarily (a view of
  // an old frame may open it late), so scan: open_ holds few frames. The
  // newest expired frame closes every frame below it.
  for (auto it = open_.rbegin(); it != open_.rend(); ++it) {
    if (it->second.deadline_ns <= now_ns) {
      Close(std::prev(it.base()), now_ns, /*evicted=*/false, out);
      break;
    }
  }
  CloseSettled(now_ns, out);
}

std::optional<int64_t> Assembler::NextDeadline() const {
  std::optional<int64_t> best;
  for (const auto& [id, f] : open_) {
    if (!best || f.deadline_ns < *best) best = f.deadline_ns;
  }
  return best;
}

void Assembler::Flush(int64_t now_ns, std::vector<v1::ViewSet>* out) {
  while (!open_.empty()) CloseOne(open_.begin(), now_ns, /*evicted=*/false, out);
  summary_.in_flight = 0;
}

void Assembler::Close(std::map<uint64_t, OpenFrame>::iterator it, int64_t now_ns, bool evicted,
                      std::vector<v1::ViewSet>* out) {
  while (open_.begin() != it) {
    auto first = open_.begin();
    if (Settled(first->second)) {
      if (first->second.count < first->second.views.size()) ++summary_.settled;
    } else {
      ++summary_.closed_in_order;
    }
    CloseOne(first, now_ns, /*evicted=*/false, out);
  }
  if (!evicted && it->second.count < it->second.views.size() && Settled(it->second)) ++summary_.settled;
  CloseOne(it, now_ns, evicted, out);
}

void Assembler::CloseOne(std::map<uint64_t, OpenFrame>::iterator it, int64_t now_ns, bool evicted,
                         std::vector<v1::ViewSet>* out) {
  OpenFrame f = std::move(it->second);
  open_.erase(it);
  summary_.in_flight = open_.size();
  Remember(f.frame_id);
  RecordSpread(f.frame_id, f.first_ns, f.last_ns);
  if (evicted) ++summary_.evicted;
  const size_t expected = f.views.size();
  if (f.count < expected && f.count < options_.RequiredViews()) {
    ++summary_.dropped;
    Log("recon")->debug("assembler: frame {} dropped with {} of {} views (min {})", f.frame_id, f.count, expected,
                        options_.RequiredViews());
    return;
  }
  v1::ViewSet set;
  set.set_schema_version(proto::kSchemaVersion);
  set.set_frame_id(f.frame_id);
  set.set_assembled_wall_ns(wall_clock_());
  if (last_emitted_) set.set_previous_frame_id(*last_emitted_);
  last_emitted_ = f.frame_id;
  bool partial = false;
  for (size_t i = 0; i < expected; ++i) {
    const std::string& cam = options_.expected_camera_ids[i];
    set.add_expected_camera_ids(cam);
    if (f.views[i]) {
      partial = partial || f.views[i]->partial();
      *set.add_views() = std::move(*f.views[i]);
    } else {
      set.add_missing_camera_ids(cam);
    }
  }
  const size_t missing = expected - f.count;
  set.set_partial(partial || missing > 0);
  if (missing > 0) {
    ++summary_.partial;
    summary_.missing_views += missing;
  } else {
    ++summary_.complete;
  }
  const double ms = (now_ns - f.first_ns) * 1e-6;
  assembly_ms_sum_ += ms;
  summary_.assembly_ms_mean = assembly_ms_sum_ / static_cast<double>(summary_.emitted());
  summary_.assembly_ms_max = std::max(summary_.assembly_ms_max, ms);
  out->push_back(std::move(set));
}

}  // namespace hullcast::recon
