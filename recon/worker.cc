#include "recon/worker.h"

#include <algorithm>
#include <limits>
#include <sstream>

#include <tbb/parallel_for.h>

#include "core/clock.h"
#include "core/config.h"
#include "core/log.h"
#include "proto/convert.h"

namespace hullcast::recon {

Status WorkerOptions::Validate() const {
  HC_RETURN_IF_ERROR(epvh.Validate());
  HC_RETURN_IF_ERROR(colour_options.Validate().WithContext("worker: colour"));
  HC_RETURN_IF_ERROR(draco.Validate().WithContext("worker: draco"));
  if (!v1::GeometryEncoding_IsValid(encoding)) return InvalidArgumentError("worker: unknown geometry encoding");
  if (Status st = ColourDecodeOptions{colour_decode_scale, {}}.Validate(); !st.ok()) return st.WithContext("worker");
  if (!(colour_crop_margin_px >= 0)) return InvalidArgumentError("worker: colour_crop_margin_px must not be negative");
  if (min_views < 2) return InvalidArgumentError("worker: min_views must be at least 2 (one view bounds nothing)");
  if (max_age_ns < 0) return InvalidArgumentError("worker: max_age must not be negative");
  return Status::Ok();
}

const std::set<std::string>& WorkerOptions::ConfigKeys() {
  static const std::set<std::string> keys{"colour", "colour_decode_scale", "encoding", "draco_position_bits",
                                             "draco_speed"};
  return keys;
}

Status WorkerOptions::ReadConfig(const YAML::Node& s, const std::string& where) {
  HC_RETURN_IF_ERROR(ReadOptional(s, "colour", where, &colour));
  HC_RETURN_IF_ERROR(ReadOptional(s, "colour_decode_scale", where, &colour_decode_scale));
  if (Status st = ColourDecodeOptions{colour_decode_scale, {}}.Validate(); !st.ok()) return st.WithContext(where);
  std::string enc = encoding == v1::GEOMETRY_ENCODING_DRACO ? "draco" : "raw";
  HC_RETURN_IF_ERROR(ReadOptional(s, "encoding", where, &enc));
  if (enc == "raw") {
    encoding = v1::GEOMETRY_ENCODING_RAW;
  } else if (enc == "draco") {
    encoding = v1::GEOMETRY_ENCODING_DRACO;
  } else {
    return InvalidArgumentError(where + ": encoding: '" + enc + "' is not raw or draco");
  }
  HC_RETURN_IF_ERROR(ReadOptional(s, "draco_position_bits", where, &draco.position_bits));
  HC_RETURN_IF_ERROR(ReadOptional(s, "draco_speed", where, &draco.speed));
  if (Status st = draco.Validate(); !st.ok()) return st.WithContext(where);
  return Status::Ok();
}

std::string WorkerSummary::ToString() const {
  std::ostringstream s;
  s << "received " << received << ", built " << built << " (partial " << partial << ", not closed " << not_closed
    << ", empty " << empty << "), errors " << errors << ", stale " << stale << ", skipped views " << skipped_views << ", coloured " << coloured << " (bad images "
    << bad_images << "), encode errors " << encode_errors << ", recon ms mean " << recon_ms_mean << " max "
    << recon_ms_max;
  return s.str();
}

Result<Worker> Worker::Create(const std::vector<CameraCalibration>& cameras, const WorkerOptions& options) {
  HC_RETURN_IF_ERROR(options.Validate());
  if (cameras.empty()) return InvalidArgumentError("worker: no cameras in the calibration");
  std::unordered_map<std::string, Camera> by_id;
  for (const auto& c : cameras) {
    if (c.id.empty()) return InvalidArgumentError("worker: a calibrated camera has no id");
    if (c.camera.width <= 0 || c.camera.height <= 0) {
      return InvalidArgumentError("worker: camera '" + c.id + "' has no image size");
    }
    if (!by_id.emplace(c.id, c.camera).second) {
      return InvalidArgumentError("worker: duplicate camera id '" + c.id + "' in the calibration");
    }
  }
  return Worker(std::move(by_id), options);
}

Result<v1::MeshFrame> Worker::ProcessMessage(std::string_view payload, std::optional<v1::MeshFrame>* drop_notice) {
  if (drop_notice) drop_notice->reset();
  v1::ViewSet set;
  if (Status s = proto::ParseInto(payload, &set); !s.ok()) {
    ++summary_.received;
    ++summary_.errors;
    return s.WithContext("worker: ViewSet");
  }
  return Process(set, drop_notice);
}

v1::MeshFrame Worker::DropNotice(const v1::ViewSet& set) {
  v1::MeshFrame notice;
  notice.set_schema_version(proto::kSchemaVersion);
  notice.set_frame_id(set.frame_id());
  if (set.has_previous_frame_id()) notice.set_previous_assembled_frame_id(set.previous_frame_id());
  notice.mutable_times()->set_assembled_wall_ns(set.assembled_wall_ns());
  return notice;
}

Result<v1::MeshFrame> Worker::Process(const v1::ViewSet& set, std::optional<v1::MeshFrame>* drop_notice) {
  ++summary_.received;
  if (drop_notice) drop_notice->reset();
  if (options_.max_age_ns > 0 && set.assembled_wall_ns() > 0) {
    const int64_t age = WallNanos() - set.assembled_wall_ns();
    if (age > options_.max_age_ns) {
      ++summary_.stale;
      if (drop_notice) *drop_notice = DropNotice(set);
      return DeadlineExceededError("frame " + std::to_string(set.frame_id()) + ": stale, assembled " +
                                   std::to_string(age / 1'000'000) + " ms ago (max " +
                                   std::to_string(options_.max_age_ns / 1'000'000) + " ms)");
    }
  }
  auto r = Build(set);
  if (!r.ok()) {
    ++summary_.errors;
    if (drop_notice) *drop_notice = DropNotice(set);
    Log("recon")->debug("worker: frame {}: {}", set.frame_id(), r.status().ToString());
  }
  return r;
}

Result<v1::MeshFrame> Worker::Build(const v1::ViewSet& set) {
  HC_RETURN_IF_ERROR(proto::Validate(set));
  const int64_t start_wall = WallNanos();
  Stopwatch sw;

  std::vector<EpvhView> views;
  std::vector<std::string> used;
  std::vector<const v1::SilhouetteFrame*> used_frames;
  views.reserve(set.views_size());
  bool skipped = false;
  int64_t trigger = std::numeric_limits<int64_t>::max();
  int64_t capture = 0;
  for (const auto& v : set.views()) {
    auto cam = cameras_.find(v.camera_id());
    std::string why;
    if (cam == cameras_.end()) {
      why = "not in the calibration";
    } else if (static_cast<int>(v.width()) != cam->second.width || static_cast<int>(v.height()) != cam->second.height) {
      why = "image " + std::to_string(v.width()) + "x" + std::to_string(v.height()) + " but calibrated " +
            std::to_string(cam->second.width) + "x" + std::to_string(cam->second.height);
    } else if (options_.skip_background_learning && v.background_learning()) {
      why = "background model still learning";
    }
    Result<Silhouette> silhouette = why.empty() ? proto::SilhouetteFromProto(v) : Result<Silhouette>(InvalidArgumentError(why));
    if (!silhouette.ok()) {
      ++summary_.skipped_views;
      skipped = true;
      Log("recon")->debug("worker: frame {}: view of '{}' skipped: {}", set.frame_id(), v.camera_id(),
                          silhouette.status().message());
      continue;
    }
    views.push_back({cam->second, std::move(silhouette).value()});
    used.push_back(v.camera_id());
    used_frames.push_back(&v);
    // The trigger time on the wall clock is not in the message (exposure is
    // in camera clocks); the earliest host receive time bounds it from above.
    if (v.receive_wall_ns() > 0) trigger = std::min(trigger, v.receive_wall_ns());
    capture = std::max(capture, v.publish_wall_ns());
  }
  if (views.size() < options_.min_views) {
    return FailedPreconditionError("frame " + std::to_string(set.frame_id()) + ": " + std::to_string(views.size()) +
                                   " usable views, need " + std::to_string(options_.min_views));
  }

  HC_ASSIGN_OR_RETURN(EpvhResult hull, ComputeEpvh(views, options_.epvh));
  const EpvhSummary& es = hull.summary;
  const bool coloured = options_.colour && Colour(set.frame_id(), views, used_frames, hull.mesh);
  const double colour_ms = sw.ElapsedMs();

  v1::MeshFrame out;
  out.set_schema_version(proto::kSchemaVersion);
  out.set_frame_id(set.frame_id());
  if (set.has_previous_frame_id()) out.set_previous_assembled_frame_id(set.previous_frame_id());
  bool draco = false;
  if (options_.encoding == v1::GEOMETRY_ENCODING_DRACO && hull.mesh.num_faces() > 0) {
    auto bytes = proto::EncodeDraco(hull.mesh, options_.draco);
    if (bytes.ok()) {
      out.set_encoding(v1::GEOMETRY_ENCODING_DRACO);
      out.set_draco(std::move(bytes).value());
      draco = true;
    } else {
      ++summary_.encode_errors;
      Log("recon")->warn("worker: frame {}: Draco encoding failed, sending RAW: {}", set.frame_id(),
                         bytes.status().ToString());
    }
  }
  if (!draco) proto::MeshToProto(hull.mesh, &out);
  const int64_t end_wall = WallNanos();
  const double ms = sw.ElapsedMs();
  auto* t = out.mutable_times();
  t->set_trigger_wall_ns(trigger == std::numeric_limits<int64_t>::max() ? 0 : trigger);
  t->set_capture_wall_ns(capture);
  t->set_assembled_wall_ns(set.assembled_wall_ns());
  t->set_recon_start_wall_ns(start_wall);
  t->set_recon_end_wall_ns(end_wall);
  if (options_.stage_times) {
    // Ends of the EPVH stages on the wall clock (cumulative from recon start).
    double at_ms = 0;
    for (auto [name, stage_ms] : {std::pair{"epvh_prepare", es.ms_prepare}, std::pair{"epvh_viewing_edges", es.ms_viewing_edges},
                                  std::pair{"epvh_walks", es.ms_walks}, std::pair{"epvh_faces", es.ms_faces},
                                  std::pair{"epvh_topology", es.ms_topology}}) {
      at_ms += stage_ms;
      auto* e = t->add_extra();
      e->set_stage(name);
      e->set_wall_ns(start_wall + static_cast<int64_t>(at_ms * 1e6));
    }
    // Finishing stages, measured by the worker's own stopwatch (includes what
    // EPVH does outside its stages, so "colour" starts where EPVH returned).
    if (coloured) {
      auto* e = t->add_extra();
      e->set_stage("colour");
      e->set_wall_ns(start_wall + static_cast<int64_t>(colour_ms * 1e6));
    }
    if (draco) {
      auto* e = t->add_extra();
      e->set_stage("draco_encode");
      e->set_wall_ns(end_wall);
    }
  }
  auto* st = out.mutable_stats();
  const bool partial = set.partial() || skipped;
  st->set_contour_vertices(es.contour_vertices);
  st->set_closed(es.closed);
  st->set_manifold(es.manifold);
  st->set_partial(partial);
  st->set_camera_count(static_cast<uint32_t>(views.size()));
  st->set_components(static_cast<uint32_t>(es.components));
  st->set_recon_ms(ms);
  for (auto& id : used) out.add_camera_ids(std::move(id));

  ++summary_.built;
  if (coloured) ++summary_.coloured;
  if (partial) ++summary_.partial;
  if (hull.mesh.num_faces() == 0) {
    // An empty stage: EPVH says not closed (no faces), but nothing is broken.
    ++summary_.empty;
  } else if (!es.closed || !es.manifold) {
    // Reported in the stats and counted, never silently passed on as watertight.
    ++summary_.not_closed;
    Log("recon")->debug("worker: frame {}: hull not closed/manifold: {}", set.frame_id(), es.ToString());
  }
  recon_ms_sum_ += ms;
  summary_.recon_ms_mean = recon_ms_sum_ / static_cast<double>(summary_.built);
  summary_.recon_ms_max = std::max(summary_.recon_ms_max, ms);
  return out;
}

bool Worker::Colour(uint64_t frame_id, const std::vector<EpvhView>& views,
                    const std::vector<const v1::SilhouetteFrame*>& frames, TriangleMesh& mesh) {
  if (mesh.num_faces() == 0) return false;
  std::vector<size_t> with_image;
  for (size_t i = 0; i < frames.size(); ++i) {
    if (!frames[i]->jpeg().empty()) with_image.push_back(i);
  }
  if (with_image.empty()) return false;
  // JPEG decoding is a large part of the colouring cost: one task per view.
  std::vector<Result<ColourView>> decoded(with_image.size(), Result<ColourView>(InternalError("not decoded")));
  auto decode = [&](size_t k) {
    const v1::SilhouetteFrame& f = *frames[with_image[k]];
    const EpvhView& view = views[with_image[k]];
    ColourDecodeOptions decode;
    decode.scale = options_.colour_decode_scale;
    decode.region = SilhouetteBox(view.silhouette, options_.colour_crop_margin_px, view.camera.width,
                                  view.camera.height);
    decoded[k] = DecodeColourView(f.jpeg(), static_cast<int>(std::max<uint32_t>(1, f.jpeg_downscale())), view.camera,
                                  decode);
  };
  if (options_.colour_options.parallel) {
    tbb::parallel_for(size_t(0), with_image.size(), decode);
  } else {
    for (size_t k = 0; k < with_image.size(); ++k) decode(k);
  }
  std::vector<Camera> cameras;
  std::vector<cv::Mat> images;
  for (size_t k = 0; k < decoded.size(); ++k) {
    if (!decoded[k].ok()) {
      ++summary_.bad_images;
      Log("recon")->debug("worker: frame {}: colour image of '{}' unusable: {}", frame_id,
                          frames[with_image[k]]->camera_id(), decoded[k].status().message());
      continue;
    }
    cameras.push_back(std::move(decoded[k]->camera));
    images.push_back(std::move(decoded[k]->image));
  }
  if (cameras.empty()) return false;
  auto s = ColourVertices(mesh, cameras, images, options_.colour_options);
  if (!s.ok()) {
    // Inputs were checked above; an error here is a bug worth seeing, but the
    // geometry is still good: send it uncoloured.
    Log("recon")->warn("worker: frame {}: colouring failed: {}", frame_id, s.status().ToString());
    mesh.colors.clear();
    return false;
  }
  return true;
}

}  // namespace hullcast::recon
