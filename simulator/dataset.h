// The studio's dataset on disk (`hullcast sim --out DIR --frames N`):
//
//   DIR/dataset.json                 motion, seed, cameras, size, frame rate, frames
//   DIR/cameras/camNN.txt            3×4 projection matrix P = K [R | t] (pinhole part)
//   DIR/cameras/camNN.yaml           OpenCV FileStorage calibration with distortion
//   DIR/frames/FFFFFF/camNN.png      colour image (8-bit RGB PNG)
//   DIR/frames/FFFFFF/maskNN.png     exact silhouette mask (255 = actor or prop)
//   DIR/frames/FFFFFF/truth.ply      actors + props, stable vertex order, vertex property `part`
//   DIR/frames/FFFFFF/parts.json     rest → world transform of every part
//
// `cameras/cam*.txt` matches only the matrices and `frames/FFFFFF/mask*.png`
// only the masks, so both globs pair directly in `hullcast reconstruct`.
#pragma once

#include <cstdint>
#include <string>

#include "core/status.h"
#include "simulator/studio.h"

namespace hullcast::sim {

struct DatasetOptions {
  std::string dir;         // created when missing
  int64_t first_frame = 0;
  int64_t frames = 60;     // >= 1
  bool images = true;      // false: truth and parts only (no PNGs)
  Status Validate() const;
};

struct DatasetSummary {
  int64_t frames = 0;
  int cameras = 0;
  size_t vertices = 0;
  size_t faces = 0;
  double render_ms = 0;  // total time in Studio::Render
  double write_ms = 0;   // total time encoding and writing files
  std::string ToString() const;
};

// Writes DIR/cameras/ (both formats) for every camera of the studio.
Status WriteCameras(const Studio& studio, const std::string& dir);
// Writes one frame's folder DIR/frames/FFFFFF/.
Status WriteFrame(const Studio& studio, const SimFrame& frame, const std::string& dir);
// The parts.json text of a frame.
std::string PartsJson(const SimFrame& frame);
// Cameras, then every frame, then dataset.json.
Status WriteDataset(const Studio& studio, const DatasetOptions& options, DatasetSummary* summary);

// "DIR/frames/000012".
std::string FrameDir(const std::string& dir, int64_t index);

}  // namespace hullcast::sim
