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
#pragma once

#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

#include "core/calibration_io.h"
#include "core/camera.h"
#include "core/status.h"
#include "proto/messages.h"
#include "recon/epvh.h"

namespace hullcast::recon {

struct WorkerOptions {
  EpvhOptions epvh;
  // Fewest usable views to attempt a hull; fewer → the frame is an error.
  size_t min_views = 2;
  // Views whose background model is still learning have unreliable masks
  // (§1.2.1): leave them out (the frame is then marked partial).
  bool skip_background_learning = true;
  // Sub-stage timestamps of EPVH in MeshFrame.times.extra.
  bool stage_times = true;
  Status Validate() const;
};

struct WorkerSummary {
  uint64_t received = 0;      // ViewSets handed in (good or bad)
  uint64_t built = 0;         // MeshFrames produced
  uint64_t errors = 0;        // ViewSets that produced no mesh (bad message, too few views, EPVH error)
  uint64_t partial = 0;       // meshes from a partial set
  uint64_t not_closed = 0;    // meshes EPVH reports not closed or not manifold
  uint64_t skipped_views = 0; // unknown camera, size mismatch, invalid polygons, background learning
  double recon_ms_mean = 0;
  double recon_ms_max = 0;
  std::string ToString() const;
};

class Worker {
 public:
  // Cameras by id; ids unique and non-empty, sizes known. InvalidArgument otherwise.
  static Result<Worker> Create(const std::vector<CameraCalibration>& cameras, const WorkerOptions& options);

  // Parses, validates and reconstructs one ViewSet payload.
  Result<v1::MeshFrame> ProcessMessage(std::string_view payload);
  // Reconstructs one ViewSet: EPVH over the usable views, geometry, stage
  // times (trigger/capture from the views, assembled, recon start/end) and
  // stats. Errors are counted and returned; the worker goes on with the next.
  Result<v1::MeshFrame> Process(const v1::ViewSet& set);

  const WorkerSummary& summary() const { return summary_; }
  const WorkerOptions& options() const { return options_; }

 private:
  Worker(std::unordered_map<std::string, Camera> cameras, WorkerOptions options)
      : cameras_(std::move(cameras)), options_(std::move(options)) {}
  Result<v1::MeshFrame> Build(const v1::ViewSet& set);

  std::unordered_map<std::string, Camera> cameras_;
  WorkerOptions options_;
  double recon_ms_sum_ = 0;
  WorkerSummary summary_;
};

}  // namespace hullcast::recon
