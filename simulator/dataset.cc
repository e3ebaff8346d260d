#include "simulator/dataset.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <tbb/parallel_for.h>

#include "core/calibration_io.h"
#include "core/clock.h"
#include "core/mesh_io.h"

namespace hullcast::sim {
namespace fs = std::filesystem;

namespace {

Status MakeDirs(const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return IoError(dir + ": cannot create directory: " + ec.message());
  return Status::Ok();
}

std::string Num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof(buf), "%.17g", v == 0.0 ? 0.0 : v);
  return buf;
}

Status WriteText(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  out.close();
  if (!out) return IoError(path + ": write failed");
  return Status::Ok();
}

}  // namespace

Status DatasetOptions::Validate() const {
  if (dir.empty()) return InvalidArgumentError("dataset: --out directory is empty");
  if (first_frame < 0) return InvalidArgumentError("dataset: first frame " + std::to_string(first_frame) + " is negative");
  if (frames < 1) return InvalidArgumentError("dataset: frames " + std::to_string(frames) + " must be >= 1");
  return Status::Ok();
}

std::string DatasetSummary::ToString() const {
  char buf[256];
  std::snprintf(buf, sizeof(buf), "%lld frames x %d cameras, truth %zu vertices / %zu faces, render %.1f ms/frame, write %.1f ms/frame",
                static_cast<long long>(frames), cameras, vertices, faces, frames ? render_ms / frames : 0.0,
                frames ? write_ms / frames : 0.0);
  return buf;
}

std::string FrameDir(const std::string& dir, int64_t index) {
  char name[32];
  std::snprintf(name, sizeof(name), "%06lld", static_cast<long long>(index));
  return (fs::path(dir) / "frames" / name).string();
}

Status WriteCameras(const Studio& studio, const std::string& dir) {
  const std::string cam_dir = (fs::path(dir) / "cameras").string();
  HC_RETURN_IF_ERROR(MakeDirs(cam_dir));
  for (int c = 0; c < studio.num_cameras(); ++c) {
    const std::string& id = studio.camera_ids()[c];
    Camera pinhole = studio.cameras()[c];
    pinhole.distortion = Distortion{};  // the text format holds the pinhole part only
    HC_RETURN_IF_ERROR(WriteProjectionMatrixFile(cam_dir + "/" + id + ".txt", pinhole));
    HC_RETURN_IF_ERROR(WriteOpenCvYaml(cam_dir + "/" + id + ".yaml", studio.cameras()[c], id));
  }
  return Status::Ok();
}

std::string PartsJson(const SimFrame& frame) {
  std::ostringstream os;
  os << "{\n  \"frame\": " << frame.index << ",\n  \"time_s\": " << Num(frame.time_s)
     << ",\n  \"convention\": \"x_world = rotation * x_rest + translation (rotation row-major)\",\n  \"parts\": [\n";
  for (size_t i = 0; i < frame.parts.size(); ++i) {
    const PartTransform& p = frame.parts[i];
    os << "    {\"name\": \"" << p.name << "\", \"part\": " << p.part << ", \"rotation\": [";
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) os << (r || c ? ", " : "") << Num(p.world_from_part.rotation(r, c));
    os << "], \"translation\": [" << Num(p.world_from_part.translation.x()) << ", "
       << Num(p.world_from_part.translation.y()) << ", " << Num(p.world_from_part.translation.z()) << "]}"
       << (i + 1 < frame.parts.size() ? "," : "") << "\n";
  }
  os << "  ]\n}\n";
  return os.str();
}

Status WriteFrame(const Studio& studio, const SimFrame& frame, const std::string& dir) {
  const std::string fdir = FrameDir(dir, frame.index);
  HC_RETURN_IF_ERROR(MakeDirs(fdir));
  const int n = static_cast<int>(frame.views.size());
  std::vector<Status> status(2 * n);
  tbb::parallel_for(0, 2 * n, [&](int job) {
    const int c = job / 2;
    const std::string& id = studio.camera_ids()[c];
    const std::vector<int> png = {cv::IMWRITE_PNG_COMPRESSION, 3};
    if (job % 2 == 0) {
      cv::Mat bgr;
      cv::cvtColor(frame.views[c].rgb, bgr, cv::COLOR_RGB2BGR);
      const std::string path = fdir + "/" + id + ".png";
      if (!cv::imwrite(path, bgr, png)) status[job] = IoError(path + ": cannot write PNG");
    } else {
      const std::string path = fdir + "/mask" + id.substr(3) + ".png";
      if (!cv::imwrite(path, frame.views[c].mask, png)) status[job] = IoError(path + ": cannot write PNG");
    }
  });
  for (const Status& s : status) HC_RETURN_IF_ERROR(s);
  if (frame.truth.num_vertices() > 0) HC_RETURN_IF_ERROR(WritePly(fdir + "/truth.ply", frame.truth));
  return WriteText(fdir + "/parts.json", PartsJson(frame));
}

Status WriteDataset(const Studio& studio, const DatasetOptions& options, DatasetSummary* summary) {
  HC_RETURN_IF_ERROR(options.Validate());
  HC_RETURN_IF_ERROR(MakeDirs(options.dir));
  HC_RETURN_IF_ERROR(WriteCameras(studio, options.dir));
  DatasetSummary sum;
  sum.cameras = studio.num_cameras();
  for (int64_t i = 0; i < options.frames; ++i) {
    Stopwatch sw;
    HC_ASSIGN_OR_RETURN(SimFrame frame, studio.Render(options.first_frame + i, options.images, true));
    sum.render_ms += sw.ElapsedMs();
    sw.Reset();
    HC_RETURN_IF_ERROR(WriteFrame(studio, frame, options.dir));
    sum.write_ms += sw.ElapsedMs();
    sum.vertices = frame.truth.num_vertices();
    sum.faces = frame.truth.num_faces();
    ++sum.frames;
  }
  const SimOptions& o = studio.options();
  std::ostringstream js;
  js << "{\n  \"motion\": \"" << o.motion << "\",\n  \"seed\": " << o.seed << ",\n  \"cameras\": [";
  for (int c = 0; c < studio.num_cameras(); ++c) js << (c ? ", " : "") << "\"" << studio.camera_ids()[c] << "\"";
  js << "],\n  \"width\": " << o.width << ",\n  \"height\": " << o.height << ",\n  \"frame_rate\": " << Num(o.frame_rate)
     << ",\n  \"first_frame\": " << options.first_frame << ",\n  \"frames\": " << options.frames
     << ",\n  \"distortion\": " << (o.distortion ? "true" : "false") << ",\n  \"truth_vertices\": " << sum.vertices
     << ",\n  \"truth_faces\": " << sum.faces << "\n}\n";
  HC_RETURN_IF_ERROR(WriteText(options.dir + "/dataset.json", js.str()));
  if (summary) *summary = sum;
  return Status::Ok();
}

}  // namespace hullcast::sim
