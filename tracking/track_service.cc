#include "tracking/track_service.h"

#include "core/log.h"
#include "proto/convert.h"

namespace hullcast::tracking {

Status TrackServiceOptions::Validate() const {
  HC_RETURN_IF_ERROR(tracker.Validate());
  HC_RETURN_IF_ERROR(transport::Endpoint::Parse(mesh_endpoint, transport::Attach::kConnect).status());
  HC_RETURN_IF_ERROR(transport::Endpoint::Parse(track_endpoint, transport::Attach::kBind).status());
  if (mesh_topic.empty() || track_topic.empty()) return InvalidArgumentError("track service: empty topic");
  if (poll.count() <= 0) return InvalidArgumentError("track service: poll must be > 0 ms");
  return Status();
}

Result<TrackServiceOptions> TrackServiceOptions::FromConfig(const StudioConfig& config) {
  TrackServiceOptions o;
  o.mesh_endpoint = config.endpoints.mesh_pub;
  o.track_endpoint = config.endpoints.track_pub;
  const YAML::Node& s = config.tracking;
  const std::string where = config.source + ": tracking";
  if (s.IsDefined() && !s.IsNull()) {
    if (!s.IsMap()) return InvalidArgumentError(where + ": must be a map");
    size_t target_vertices = o.tracker.segmentation.target_vertices;
    int icp_iterations = o.tracker.icp.max_iterations;
    HC_RETURN_IF_ERROR(ReadOptional(s, "epsilon", where, &o.tracker.epsilon));
    HC_RETURN_IF_ERROR(ReadOptional(s, "target_vertices", where, &target_vertices));
    HC_RETURN_IF_ERROR(ReadOptional(s, "max_points_per_segment", where, &o.tracker.max_points_per_segment));
    HC_RETURN_IF_ERROR(ReadOptional(s, "icp_points_per_segment", where, &o.tracker.icp_points_per_segment));
    HC_RETURN_IF_ERROR(ReadOptional(s, "window_frames", where, &o.tracker.window_frames));
    HC_RETURN_IF_ERROR(ReadOptional(s, "region_min_vertices", where, &o.tracker.region_min_vertices));
    HC_RETURN_IF_ERROR(ReadOptional(s, "points_per_segment", where, &o.points_per_segment));
    HC_RETURN_IF_ERROR(ReadOptional(s, "retire_reliability", where, &o.tracker.retire_reliability));
    HC_RETURN_IF_ERROR(ReadOptional(s, "retire_after_frames", where, &o.tracker.retire_after_frames));
    HC_RETURN_IF_ERROR(ReadOptional(s, "icp_iterations", where, &icp_iterations));
    o.tracker.segmentation.target_vertices = target_vertices;
    o.tracker.icp.max_iterations = icp_iterations;
  }
  HC_RETURN_IF_ERROR(o.Validate().WithContext(where));
  return o;
}

v1::TrackFrame ToTrackFrame(const v1::MeshFrame& mesh, const TrackerFrame& tracked, const TrackServiceOptions& options,
                            const Tracker* tracker) {
  v1::TrackFrame out;
  out.set_schema_version(proto::kSchemaVersion);
  out.set_frame_id(mesh.frame_id());
  *out.mutable_mesh_times() = mesh.times();
  const uint32_t nv = static_cast<uint32_t>(tracked.primary.size());
  out.set_vertex_count(nv);
  for (const TrackedSegment& s : tracked.segments) {
    v1::Segment* seg = out.add_segments();
    seg->set_id(s.id);
    seg->set_reliability(static_cast<float>(std::clamp(s.reliability, 0.0, 1.0)));
    proto::RigidToProto(s.frame_from_seed, seg->mutable_frame_from_seed());
    // A seed frame "after" this one means the sequencer restarted its count.
    seg->set_seed_frame_id(std::min<uint64_t>(s.seed_frame_id.value, mesh.frame_id()));
    seg->set_vertex_count(static_cast<uint32_t>(s.vertex_count));
  }
  if (options.vertex_segments) {
    auto* vs = out.mutable_vertex_segments();
    vs->Reserve(static_cast<int>(tracked.primary.size()));
    for (const int32_t p : tracked.primary) vs->Add(p == kNoTrackedSegment ? proto::kNoSegment : static_cast<uint32_t>(p));
  }
  if (options.overlaps) {
    v1::Memberships* m = out.mutable_overlaps();
    const int n = static_cast<int>(tracked.overlap_vertices.size());
    m->mutable_vertex_ids()->Reserve(n);
    m->mutable_segment_ids()->Reserve(n);
    m->mutable_weights()->Reserve(n);
    for (int i = 0; i < n; ++i) {
      m->add_vertex_ids(tracked.overlap_vertices[i]);
      m->add_segment_ids(tracked.overlap_segments[i]);
      m->add_weights(std::clamp(tracked.overlap_weights[i], 0.0f, 1.0f));
    }
  }
  if (options.points_per_segment > 0) {
    // A few of each segment's points, spread over its point set: enough for a
    // client to draw the segment's motion without the whole set.
    v1::TrackPoints* pts = out.mutable_points();
    for (const TrackedSegment& s : tracked.segments) {
      const size_t n = s.point_positions.size();
      const size_t k = std::min(n, options.points_per_segment);
      for (size_t i = 0; i < k; ++i) {
        const size_t j = i * n / k;
        pts->add_track_ids(TrackId(s.id, s.point_ids[j]));
        const uint32_t v = s.point_vertices[j];
        pts->add_vertex_ids(v < nv ? v : proto::kNoVertex);
        for (int c = 0; c < 3; ++c) pts->add_positions(static_cast<float>(s.point_positions[j][c]));
      }
    }
  }
  if (options.trajectories && tracker != nullptr) {
    for (const TrackedSegment& s : tracked.segments) {
      const auto history = tracker->History(s.id);
      if (history.empty()) continue;
      const Eigen::Vector3d c = tracker->SeedCentroid(s.id);
      v1::Trajectory* t = out.add_trajectories();
      t->set_track_id(TrackId(s.id, kCentroidPoint));
      t->set_start_frame_id(std::min<uint64_t>(history.front().first.value, mesh.frame_id()));
      for (const auto& [frame, pose] : history) {
        const Eigen::Vector3d p = pose * c;
        for (int k = 0; k < 3; ++k) t->add_positions(static_cast<float>(p[k]));
      }
    }
  }
  out.set_tracked_wall_ns(WallNanos());
  return out;
}

Result<std::unique_ptr<TrackService>> TrackService::Create(const TrackServiceOptions& options) {
  HC_RETURN_IF_ERROR(options.Validate());
  TrackerOptions tracker_options = options.tracker;
  // TrackFrame.points are taken from the segments' reported points.
  if (options.points_per_segment > 0) tracker_options.report_points = true;
  HC_ASSIGN_OR_RETURN(Tracker tracker, Tracker::Create(tracker_options));
  HC_ASSIGN_OR_RETURN(auto mesh_ep, transport::Endpoint::Parse(options.mesh_endpoint, transport::Attach::kConnect));
  HC_ASSIGN_OR_RETURN(auto track_ep, transport::Endpoint::Parse(options.track_endpoint, transport::Attach::kBind));
  transport::SocketOptions sub_options;
  sub_options.subscriptions = {options.mesh_topic};
  HC_ASSIGN_OR_RETURN(zmq::socket_t sub, transport::MakeSocket(zmq::socket_type::sub, mesh_ep, sub_options));
  HC_ASSIGN_OR_RETURN(zmq::socket_t pub, transport::MakeSocket(zmq::socket_type::pub, track_ep));
  transport::LiveReceiverOptions live;
  live.keep_per_topic = 1;  // only the newest mesh: never queue behind a slow frame
  std::unique_ptr<TrackService> service(
      new TrackService(options, std::move(tracker), transport::LiveReceiver(std::move(sub), live), std::move(pub)));
  service->track_address_ = transport::LastEndpoint(service->pub_);
  Log("tracking")->info("track: SUB {} topic '{}', PUB {} topic '{}'", mesh_ep.ToString(), options.mesh_topic,
                        service->track_address_, options.track_topic);
  return service;
}

Result<bool> TrackService::Step(const Deadline& deadline) {
  auto received = receiver_.Receive(deadline);
  counters_.dropped = receiver_.dropped();
  if (!received.ok()) {
    if (received.status().code() == StatusCode::kDeadlineExceeded) return false;
    if (received.status().code() == StatusCode::kDataLoss) {
      ++counters_.bad_messages;
      Log("tracking")->warn("track: bad message: {}", received.status().ToString());
      return false;
    }
    return received.status();
  }
  ++counters_.received;
  auto bad = [&](const Status& s) {
    ++counters_.bad_messages;
    Log("tracking")->warn("track: bad MeshFrame on '{}' ({} so far): {}", received->topic, counters_.bad_messages,
                          s.ToString());
    return false;
  };
  auto frame = proto::ParseMessage<v1::MeshFrame>(received->bytes());
  if (!frame.ok()) return bad(frame.status());
  if (Status s = proto::Validate(*frame); !s.ok()) return bad(s);
  auto mesh = proto::MeshFromProto(*frame);
  if (!mesh.ok()) return bad(mesh.status());

  Stopwatch watch;
  const TrackerFrame tracked = tracker_.Track(*mesh, FrameId(frame->frame_id()));
  counters_.last_ms = watch.ElapsedMs();
  if (tracked.summary.degenerate) ++counters_.degenerate;
  if (!tracked.summary.warnings.empty()) {
    Log("tracking")->warn("track: frame {}: {}", frame->frame_id(), tracked.summary.warnings.front());
  }
  Log("tracking")->debug("track: {}", tracked.summary.ToString());

  const v1::TrackFrame out = ToTrackFrame(*frame, tracked, options_, &tracker_);
  if (Status s = transport::Send(pub_, options_.track_topic, out); !s.ok()) {
    ++counters_.publish_errors;
    Log("tracking")->warn("track: publish failed: {}", s.ToString());
    return false;
  }
  ++counters_.published;
  return true;
}

Status TrackService::Run(const std::atomic<bool>& stop) {
  uint64_t last_report = 0;
  while (!stop.load()) {
    auto r = Step(Deadline(options_.poll));
    if (!r.ok()) {
      if (stop.load()) break;
      return r.status();
    }
    if (counters_.received >= last_report + 250) {
      last_report = counters_.received;
      Log("tracking")->info("track: {} received, {} published, {} dropped, {} bad, {} degenerate, last {:.1f} ms",
                            counters_.received, counters_.published, counters_.dropped, counters_.bad_messages,
                            counters_.degenerate, counters_.last_ms);
    }
  }
  Log("tracking")->info("track: stopping: {} received, {} published, {} dropped, {} bad", counters_.received,
                        counters_.published, counters_.dropped, counters_.bad_messages);
  return Status();
}

}  // namespace hullcast::tracking
