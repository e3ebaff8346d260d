// A recon worker (DESIGN.md §1–2): one ViewSet in, one MeshFrame out. Workers
// are frame-parallel (any number, on any host; each frame is also parallel
// inside EPVH through oneTBB) and stateless apart from the calibration.
//
// Calibration: SilhouetteFrames carry no camera model (they would repeat the
// same ~200 bytes per camera and frame), so a worker gets the room's cameras
// at start-up, by camera id — from the studio calibration file the config
// names (`recon.calibration` or the top-level `calibration`), or, for the
// simulated room, from the simulator (app/cmd_recon.cc). A view whose camera is
// not in the calibration, or whose image size differs from the calibrated one,
// is skipped and counted (its polygons would be interpreted in the wrong
// pixel frame).
//
// Silhouette polygons are in the pixel coordinates of the distorted image;
// EPVH undistorts contour points itself (recon/epvh.h).
//
// Finishing (thesis §1.2.2, METHODS.md "Mesh finishing"): when the views carry
// colour images (SilhouetteFrame.jpeg, sent by the capture daemon with
// `capture.send_jpeg`, optionally downscaled), the hull's vertices are coloured
// with the median over the cameras that see them, visibility by Embree ray
// casting against the hull (recon/finishing.h); a view whose JPEG does not
// decode or has the wrong size gives no colour (counted), the frame is still
// built. Views without a JPEG give no colour; no JPEG at all → no colours.
// The geometry goes out RAW or Draco-compressed (proto/draco_codec.h; its
// sequential coder keeps vertex ids, which TrackFrames refer to).
#pragma once

#include <cstdint>
#include <optional>
#include <set>
#include <string>
#include <unordered_map>
#include <vector>

#include "core/calibration_io.h"
#include <yaml-cpp/yaml.h>

#include "core/camera.h"
#include "core/status.h"
#include "proto/draco_codec.h"
#include "proto/messages.h"
#include "recon/epvh.h"
#include "recon/finishing.h"

namespace hullcast::recon {

struct WorkerOptions {
  EpvhOptions epvh;
  // Fewest usable views to attempt a hull; fewer → the frame is an error.
  size_t min_views = 2;
  // Views whose background model is still learning have unreliable masks
  // (§1.2.1): leave them out (the frame is then marked partial).
  bool skip_background_learning = true;
  // A ViewSet assembled longer ago than this when the worker takes it up is
  // dropped unbuilt (counted as stale): frames pile up in hidden queues (the
  // TCP buffers between assembler and worker hold dozens of ViewSets) when
  // the pool is slower than the frame rate, and a live stream is better off
  // without a frame seconds old than with every later frame delayed by it.
  // 0 = never (the default of the pure logic: tests replay old times);
  // ReconOptions::FromConfig sets 25 frame periods for the live daemons.
  int64_t max_age_ns = 0;
  // Sub-stage timestamps of EPVH (and colour, encode) in MeshFrame.times.extra.
  bool stage_times = true;
  // Per-vertex colour from the views' JPEGs (see above); false leaves meshes uncoloured.
  bool colour = true;
  ColourOptions colour_options;
  // The views' JPEGs are decoded at 1/colour_decode_scale (1, 2, 4 or 8;
  // libjpeg's scaled IDCT, recon/finishing.h ColourDecodeOptions) and only
  // inside the silhouette's bounding box (+ colour_crop_margin_px pixels;
  // the hull projects into every silhouette it was carved from, so no vertex
  // samples outside it, and the colours are those of a whole decode). The
  // crop halves the decode CPU of the latency bench's room (8 × 320×240:
  // 1.1 vs 2.4 ms a frame); scale 2 saves only 0.2 ms more there and moves
  // the colours by ~8 levels on average (tests/bench/latency/worker_bench),
  // so it stays 1 for small images.
  int colour_decode_scale = 1;
  double colour_crop_margin_px = 4;
  // MeshFrame geometry: GEOMETRY_ENCODING_RAW arrays or GEOMETRY_ENCODING_DRACO.
  v1::GeometryEncoding encoding = v1::GEOMETRY_ENCODING_RAW;
  proto::DracoOptions draco;
  Status Validate() const;

  // The worker's keys of the studio config's `recon:` section (ReconOptions::
  // FromConfig accepts them and calls ReadConfig):
  //   colour: true          # colour vertices from the views' JPEGs
  //   colour_decode_scale: 1  # decode the JPEGs at 1/scale (1, 2, 4, 8)
  //   encoding: raw         # raw | draco (MeshFrame geometry)
  //   draco_position_bits: 14
  //   draco_speed: 7        # 0 = smallest .. 10 = fastest
  static const std::set<std::string>& ConfigKeys();
  // Missing keys keep the current values; errors name `where` and the key.
  Status ReadConfig(const YAML::Node& recon_section, const std::string& where);
};

struct WorkerSummary {
  uint64_t received = 0;      // ViewSets handed in (good or bad)
  uint64_t built = 0;         // MeshFrames produced
  uint64_t errors = 0;        // ViewSets that produced no mesh (bad message, too few views, EPVH error)
  uint64_t stale = 0;         // ViewSets older than max_age_ns: dropped unbuilt (not in errors)
  uint64_t partial = 0;       // meshes from a partial set
  uint64_t not_closed = 0;    // non-empty meshes EPVH reports not closed or not manifold
  uint64_t empty = 0;         // empty hulls (nothing in view): valid, not counted as not closed (proto/hull_kind.h)
  uint64_t skipped_views = 0; // unknown camera, size mismatch, invalid polygons, background learning
  uint64_t coloured = 0;      // meshes with per-vertex colours
  uint64_t bad_images = 0;    // view JPEGs that did not decode or had the wrong size (view gives no colour)
  uint64_t encode_errors = 0; // Draco refused the mesh: sent RAW instead
  double recon_ms_mean = 0;
  double recon_ms_max = 0;
  std::string ToString() const;
};

class Worker {
 public:
  // Cameras by id; ids unique and non-empty, sizes known. InvalidArgument otherwise.
  static Result<Worker> Create(const std::vector<CameraCalibration>& cameras, const WorkerOptions& options);

  // Parses, validates and reconstructs one ViewSet payload. When it builds
  // no mesh from a ViewSet that parsed (stale, too few views, an EPVH error)
  // and `drop_notice` is given, *drop_notice is set to the notice for the
  // sequencer (DropNotice below; recon/sequencer.h "Drop notices"); a payload
  // that does not parse names no frame and gives none.
  Result<v1::MeshFrame> ProcessMessage(std::string_view payload, std::optional<v1::MeshFrame>* drop_notice = nullptr);
  // Reconstructs one ViewSet: EPVH over the usable views, geometry, stage
  // times (trigger/capture from the views, assembled, recon start/end) and
  // stats. Errors are counted and returned; the worker goes on with the next.
  // A stale ViewSet (max_age_ns) is DeadlineExceeded, counted as stale.
  Result<v1::MeshFrame> Process(const v1::ViewSet& set, std::optional<v1::MeshFrame>* drop_notice = nullptr);
  // The sequencer's notice that `set` will give no mesh: a MeshFrame without
  // geometry holding the frame id, the assembler's previous frame id and
  // the assembled time (sent under recon_daemon.h kDropNoticeTopic).
  static v1::MeshFrame DropNotice(const v1::ViewSet& set);

  const WorkerSummary& summary() const { return summary_; }
  const WorkerOptions& options() const { return options_; }

 private:
  Worker(std::unordered_map<std::string, Camera> cameras, WorkerOptions options)
      : cameras_(std::move(cameras)), options_(std::move(options)) {}
  Result<v1::MeshFrame> Build(const v1::ViewSet& set);
  // Colours `mesh` from the JPEGs of the used views (`frames[i]` is the message
  // of `views[i]`); false when no view had a usable image.
  bool Colour(uint64_t frame_id, const std::vector<EpvhView>& views,
              const std::vector<const v1::SilhouetteFrame*>& frames, TriangleMesh& mesh);

  std::unordered_map<std::string, Camera> cameras_;
  WorkerOptions options_;
  double recon_ms_sum_ = 0;
  WorkerSummary summary_;
};

}  // namespace hullcast::recon
