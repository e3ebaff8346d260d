// The Studio side of serving: the renderer as a frame source, and the loop
// `hullcast sim --serve` runs. Apart from gv_server.cc so that the GigE Vision
// server links (and is tested) without the renderer.
#include <limits>

#include "simulator/gv_frame_source.h"
#include "simulator/gv_server.h"
#include "simulator/studio.h"

namespace hullcast::sim {

int StudioFrameSource::num_cameras() const { return studio_.num_cameras(); }
std::string StudioFrameSource::camera_id(int camera) const { return studio_.camera_ids().at(camera); }
cv::Size StudioFrameSource::image_size(int) const {
  return {studio_.options().width, studio_.options().height};
}
double StudioFrameSource::TimeOfFrame(int64_t frame) const { return studio_.TimeOfFrame(frame); }
Status StudioFrameSource::RenderRgb(int64_t frame, int camera, cv::Mat* rgb) const {
  RenderedView view;
  // On the server's render threads, one view per thread: no nested parallel loop.
  HC_RETURN_IF_ERROR(studio_.RenderView(frame, camera, &view, /*parallel=*/false));
  *rgb = view.rgb;
  return Status::Ok();
}

Status ServeCameras(const Studio& studio, const ServeOptions& options, std::atomic<bool>* stop, ServeReport* report,
                    int64_t max_frames) {
  StudioFrameSource source(studio);
  HC_ASSIGN_OR_RETURN(auto server, GvServer::Start(source, options));
  // A daemon loop, not a test: it only checks the stop flag and the frame goal.
  while (!(stop != nullptr && stop->load())) {
    if (max_frames > 0) {
      bool done = true;
      for (int i = 0; i < server->num_cameras() && done; ++i) {
        done = server->record().Count(i) >= static_cast<size_t>(max_frames);
      }
      if (done) break;
    }
    server->record().WaitForCount(0, std::numeric_limits<size_t>::max(), std::chrono::milliseconds(50));
  }
  if (report != nullptr) *report = server->Report();
  server->Stop();
  return Status::Ok();
}

}  // namespace hullcast::sim
