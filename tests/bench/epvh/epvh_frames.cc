// EPVH over simulated frames (issue 4, acceptance 2 helper): renders the
// simulator's masks, extracts contours and reports, per frame, whether the
// hull is closed and manifold, with the summary of every frame that is not.
// Run: epvh_frames [motion=handshake] [cameras=8] [frames=50] [width=640 height=480]
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "core/mesh.h"
#include "recon/contours.h"
#include "recon/epvh.h"
#include "simulator/studio.h"

using namespace hullcast;
using namespace hullcast::recon;

int main(int argc, char** argv) {
  sim::SimOptions o;
  o.motion = argc > 1 ? argv[1] : "handshake";
  o.num_cameras = argc > 2 ? std::atoi(argv[2]) : 8;
  const int frames = argc > 3 ? std::atoi(argv[3]) : 50;
  if (argc > 5) {
    o.width = std::atoi(argv[4]);
    o.height = std::atoi(argv[5]);
  }
  o.seed = 1;
  auto studio = sim::Studio::Create(o);
  if (!studio.ok()) {
    std::printf("studio: %s\n", studio.status().ToString().c_str());
    return 1;
  }
  int good = 0, nonempty = 0;
  double ms = 0;
  for (int f = 0; f < frames; ++f) {
    std::vector<EpvhView> views;
    for (int c = 0; c < (*studio)->num_cameras(); ++c) {
      cv::Mat mask;
      Status st = (*studio)->RenderMask(f, c, &mask);
      if (!st.ok()) {
        std::printf("mask: %s\n", st.ToString().c_str());
        return 1;
      }
      auto contours = ExtractContours(mask);
      if (!contours.ok()) return 1;
      views.push_back({(*studio)->cameras()[c], contours->silhouette});
    }
    auto r = ComputeEpvh(views);
    if (!r.ok()) {
      std::printf("frame %d: %s\n", f, r.status().ToString().c_str());
      continue;
    }
    if (r->mesh.faces.empty()) continue;
    ++nonempty;
    ms += r->summary.ms_total;
    const TopologyReport topo = AnalyzeTopology(r->mesh);
    if (topo.closed && topo.manifold && topo.oriented) {
      ++good;
    } else {
      std::printf("frame %d: %s\n    %s\n", f, topo.ToString().c_str(), r->summary.ToString().c_str());
    }
  }
  std::printf("%s, %d cameras %dx%d: %d frames, %d non-empty, %d closed+manifold, mean %.2f ms\n", o.motion.c_str(),
              o.num_cameras, o.width, o.height, frames, nonempty, good, nonempty ? ms / nonempty : 0.0);
  return good == nonempty ? 0 : 2;
}
