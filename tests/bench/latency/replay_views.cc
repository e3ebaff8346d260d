#include "tests/bench/latency/replay_views.h"

#include "capture/jpeg.h"
#include "capture/silhouette.h"
#include "proto/convert.h"
#include "simulator/studio.h"

namespace hullcast::bench {

Result<ReplayRoom> RenderReplay(const std::string& config, int distinct) {
  YAML::Node room;
  try {
    room = YAML::LoadFile(config);
  } catch (const YAML::Exception& e) {
    return InvalidArgumentError(config + ": " + e.what());
  }
  return RenderReplaySim(room["sim"], config + ": sim", distinct);
}

Result<ReplayRoom> RenderReplaySim(const YAML::Node& sim, const std::string& where, int distinct) {
  HC_ASSIGN_OR_RETURN(auto options, sim::SimOptions::FromYaml(sim, where));
  HC_ASSIGN_OR_RETURN(auto studio, sim::Studio::Create(options));
  ReplayRoom out;
  for (int c = 0; c < studio->num_cameras(); ++c) out.cameras.push_back({studio->camera_ids()[c], studio->cameras()[c]});
  out.frames.resize(distinct);
  capture::SilhouetteExtractor extractor;  // capture's defaults, as capture_daemon.cc
  capture::JpegImage jpeg;
  for (int k = 0; k < distinct; ++k) {
    for (int c = 0; c < studio->num_cameras(); ++c) {
      sim::RenderedView view;
      HC_RETURN_IF_ERROR(studio->RenderView(options.empty_frames + k, c, &view));
      cv::Mat mask;
      capture::SilhouetteResult result;
      HC_RETURN_IF_ERROR(extractor.ProcessMask(view.mask, &mask, &result));
      v1::SilhouetteFrame msg;
      msg.set_schema_version(proto::kSchemaVersion);
      msg.set_camera_id(studio->camera_ids()[c]);
      msg.set_camera_index(static_cast<uint32_t>(c));
      msg.set_width(static_cast<uint32_t>(view.rgb.cols));
      msg.set_height(static_cast<uint32_t>(view.rgb.rows));
      proto::SilhouetteToProto(result.silhouette, &msg);
      const ImageView rgb{view.rgb.data, view.rgb.cols, view.rgb.rows, 3, view.rgb.step};
      HC_RETURN_IF_ERROR(capture::EncodeJpeg(rgb, capture::JpegOptions{}, &jpeg));
      msg.set_jpeg(jpeg.bytes.data(), jpeg.bytes.size());
      msg.set_jpeg_downscale(1);
      out.frames[k].push_back(std::move(msg));
    }
  }
  return out;
}

}  // namespace hullcast::bench
