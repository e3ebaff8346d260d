// The synthetic studio (issue 3): animated actors and props on a chroma-green
// stage, seen by calibrated cameras and rendered by Embree ray casting, with exact
// ground truth (masks, the actors' mesh with stable vertex ids and part labels,
// part transforms). Everything is a pure function of (options, frame index): the
// same seed gives the same images bit for bit, so any number of processes or
// threads (the GigE Vision server renders per camera on trigger) agree on the
// scene instant of a frame index.
//
// World frame: metres, z up, floor at z = 0, stage centre at the origin.
// Cameras: OpenCV convention (core/camera.h), ids "cam00".."camNN".
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <yaml-cpp/yaml.h>

#include "core/camera.h"
#include "core/mesh.h"
#include "core/rigid3.h"
#include "core/status.h"

namespace hullcast::sim {

// Options of the studio, parsed from the studio config's `sim:` section (keys =
// field names). Defaults describe the default room: 8 cameras on a ring at two
// heights, 640×480 at 25 Hz, no lens distortion.
struct SimOptions {
  std::string motion = "walk";  // walk | dance | handshake | enter_exit | juggle | spin
  uint64_t seed = 1;            // drives motion parameters, clothing and sensor noise
  int num_cameras = 8;          // 1..64
  std::string layout = "ring";  // ring | dome
  // Ring layout: camera i sits at height ring_heights[i % size]; empty = {1.0, 2.2} m.
  std::vector<double> ring_heights;
  double ring_radius = 3.5;     // m, distance of the cameras from the stage axis (ring and dome)
  int width = 640, height = 480;  // pixels, up to 1920×1080
  double frame_rate = 25.0;     // Hz; TimeOfFrame(i) = i / frame_rate
  double focal_px = 0.0;        // 0 = chosen so that the whole capture volume is in view
  bool distortion = false;      // mild barrel distortion (k1, k2, p1, p2) when true
  double noise_sigma = 2.0;     // sensor noise, grey levels (per channel, at 0 dB gain)
  double shadow_strength = 0.6; // 0 = no shadows, 1 = key light fully blocked in shadow
  double flicker = 0.0;         // relative amplitude of lighting flicker (per frame, seeded)
  double exposure_us = 10000;   // brightness scales with exposure / 10 ms
  double gain_db = 0;           // brightness and noise scale with 10^(gain/20)
  double actor_height = 1.75;   // m; e.g. 1.2 for a child (all actors scale with it)
  double mesh_step = 0.04;      // m, grid step of the actor surface extraction (~10k triangles per adult)
  // Frames of the empty stage before the performance starts (frame `empty_frames`
  // shows the motion's instant 0): what a capture room records first to learn
  // its background model (§1.2.1). The actors are moved far above every
  // camera's view meanwhile, so masks are empty and no shadow falls.
  int empty_frames = 0;

  Status Validate() const;
  // Missing keys keep their defaults; errors name `where` and the key. Keys other
  // than the ones above are left to other readers (faults, serving) and ignored.
  static Result<SimOptions> FromYaml(const YAML::Node& sim_section, const std::string& where);
};

struct RenderedView {
  cv::Mat rgb;   // CV_8UC3, RGB order (not OpenCV's BGR)
  cv::Mat mask;  // CV_8UC1, 255 where the pixel centre's primary ray hits an actor or prop, else 0
};

// Part ids: actor a, bone b → a * kPartsPerActor + b; prop k → kFirstPropPart + k.
inline constexpr int32_t kPartsPerActor = 32;
inline constexpr int32_t kFirstPropPart = 1000;

struct PartTransform {
  std::string name;  // "actor0/l_forearm", "prop0/club"
  int32_t part;      // the value of the truth mesh's "part" attribute on this part's vertices
  // Rest pose → world at this instant: a vertex bound only to this part moves as
  // x(t) = world_from_part(t) * x_rest, with x_rest its position in Studio::RestMesh()
  // (actors in their rest pose at the origin facing +x, props centred at the origin
  // with their long axis along z). Skinned vertices near joints blend several parts.
  Rigid3d world_from_part;
};

struct SimFrame {
  int64_t index = 0;
  double time_s = 0;
  std::vector<RenderedView> views;  // one per camera, empty when images were not requested
  // Actors then props, stable vertex order and connectivity over frames (vertex
  // ids are trajectories); colours; int attribute "part"; the stage is not in it.
  TriangleMesh truth;               // empty when truth was not requested
  std::vector<PartTransform> parts; // every bone of every actor, then every prop
};

class Studio {
 public:
  static Result<std::unique_ptr<Studio>> Create(const SimOptions& options);
  ~Studio();

  const SimOptions& options() const;
  int num_cameras() const;
  const std::vector<Camera>& cameras() const;         // index = camera index
  const std::vector<std::string>& camera_ids() const; // "cam00".."camNN"
  double TimeOfFrame(int64_t index) const;            // index / frame_rate

  // The scene instant of frame `index` (any integer ≥ 0; motions loop). Thread-safe;
  // parallel over cameras and pixels (oneTBB).
  Result<SimFrame> Render(int64_t index, bool images = true, bool truth = true) const;
  // One camera only (the GigE Vision server renders per camera on trigger).
  // Thread-safe; the posed scene of the last few frame indices is cached, so
  // N cameras asking for the same index build it once. parallel = false keeps
  // the work on the calling thread (for callers that render views side by
  // side on threads of their own); the image is the same.
  Status RenderView(int64_t index, int camera, RenderedView* out, bool parallel = true) const;
  // Mask only (no shading, no shadow rays): the fast path for silhouette tests.
  Status RenderMask(int64_t index, int camera, cv::Mat* mask) const;

  // The truth mesh in the actors' rest pose (same vertex order as SimFrame::truth).
  const TriangleMesh& RestMesh() const;

  Studio(const Studio&) = delete;
  Studio& operator=(const Studio&) = delete;

  struct Impl;

 private:
  explicit Studio(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// Names of the motions, in the order of the documentation.
const std::vector<std::string>& MotionNames();

}  // namespace hullcast::sim
