#include "simulator/studio.h"

#include <algorithm>

#include <cstdio>
#include <deque>
#include <future>
#include <map>
#include <mutex>

#include "core/clock.h"
#include "core/log.h"
#include "simulator/render.h"
#include "simulator/rig.h"
#include "simulator/scene.h"

namespace hullcast::sim {

struct Studio::Impl {
  SimOptions options;
  std::unique_ptr<Scene> scene;
  std::vector<Camera> cameras;
  std::vector<std::string> ids;
  std::unique_ptr<Renderer> renderer;

  // Posed frames of the last few indices: the GigE Vision server renders each
  // camera on its own trigger, so N cameras ask for the same index N times.
  using Entry = std::shared_future<std::shared_ptr<const FrameGeometry>>;
  static constexpr size_t kCacheSize = 6;
  mutable std::mutex mutex;
  mutable std::map<int64_t, Entry> cache;
  mutable std::deque<int64_t> order;

  std::shared_ptr<const FrameGeometry> Frame(int64_t index) const {
    std::promise<std::shared_ptr<const FrameGeometry>> promise;
    Entry entry;
    bool build = false;
    {
      std::lock_guard<std::mutex> lock(mutex);
      auto it = cache.find(index);
      if (it != cache.end()) {
        entry = it->second;
      } else {
        entry = promise.get_future().share();
        cache.emplace(index, entry);
        order.push_back(index);
        while (order.size() > kCacheSize) {
          cache.erase(order.front());
          order.pop_front();
        }
        build = true;
      }
    }
    if (build) {
      const int64_t performance_index = std::max<int64_t>(0, index - options.empty_frames);
      const double t = static_cast<double>(performance_index) / options.frame_rate;
      PosedScene posed = scene->Pose(t);
      if (index < options.empty_frames) {
        // Empty stage: lift everything 10 km, above every camera's frustum and
        // outside the path from the stage to the key light.
        const Eigen::Vector3d lift(0, 0, 1e4);
        for (auto& p : posed.positions) p += lift;
        for (auto& actor : posed.bones)
          for (Rigid3d& b : actor) b.translation += lift;
        for (Rigid3d& p : posed.props) p.translation += lift;
      }
      promise.set_value(renderer->Build(index, std::move(posed)));
    }
    return entry.get();
  }
};

Studio::Studio(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Studio::~Studio() = default;

Result<std::unique_ptr<Studio>> Studio::Create(const SimOptions& options) {
  HC_RETURN_IF_ERROR(options.Validate());
  auto impl = std::make_unique<Impl>();
  impl->options = options;
  Stopwatch sw;
  HC_ASSIGN_OR_RETURN(impl->scene, Scene::Create(options));
  impl->cameras = MakeCameraRig(options, impl->scene->capture_radius(), impl->scene->capture_height());
  for (int i = 0; i < options.num_cameras; ++i) {
    char id[16];
    std::snprintf(id, sizeof(id), "cam%02d", i);
    impl->ids.push_back(id);
    HC_RETURN_IF_ERROR(impl->cameras[i].Validate().WithContext(id));
  }
  impl->renderer = std::make_unique<Renderer>(*impl->scene, impl->cameras, options);
  Log("sim")->info("studio: motion {}, {} actor(s), {} vertices, {} faces, {} cameras {}x{}, built in {:.0f} ms",
                   options.motion, impl->scene->num_actors(), impl->scene->rest().num_vertices(),
                   impl->scene->rest().num_faces(), options.num_cameras, options.width, options.height, sw.ElapsedMs());
  return std::unique_ptr<Studio>(new Studio(std::move(impl)));
}

const SimOptions& Studio::options() const { return impl_->options; }
int Studio::num_cameras() const { return static_cast<int>(impl_->cameras.size()); }
const std::vector<Camera>& Studio::cameras() const { return impl_->cameras; }
const std::vector<std::string>& Studio::camera_ids() const { return impl_->ids; }
double Studio::TimeOfFrame(int64_t index) const { return static_cast<double>(index) / impl_->options.frame_rate; }
const TriangleMesh& Studio::RestMesh() const { return impl_->scene->rest(); }

Result<SimFrame> Studio::Render(int64_t index, bool images, bool truth) const {
  if (index < 0) return InvalidArgumentError("sim: frame index " + std::to_string(index) + " is negative");
  const auto frame = impl_->Frame(index);
  SimFrame out;
  out.index = index;
  out.time_s = TimeOfFrame(index);
  if (images) impl_->renderer->RenderAll(*frame, true, &out.views);
  if (truth) {
    const TriangleMesh& rest = impl_->scene->rest();
    out.truth.positions = frame->posed.positions;
    out.truth.faces = rest.faces;
    out.truth.colors = rest.colors;
    out.truth.int_attributes = rest.int_attributes;
    out.truth.normals.resize(rest.num_vertices());
    for (size_t v = 0; v < rest.num_vertices(); ++v)
      out.truth.normals[v] = Eigen::Vector3d(frame->normals[3 * v], frame->normals[3 * v + 1], frame->normals[3 * v + 2]);
  }
  const auto& names = impl_->scene->part_names();
  size_t k = 0;
  for (const auto& bones : frame->posed.bones)
    for (const Rigid3d& b : bones) {
      out.parts.push_back({names[k].first, names[k].second, b});
      ++k;
    }
  for (const Rigid3d& p : frame->posed.props) {
    out.parts.push_back({names[k].first, names[k].second, p});
    ++k;
  }
  return out;
}

Status Studio::RenderView(int64_t index, int camera, RenderedView* out, bool parallel) const {
  if (index < 0) return InvalidArgumentError("sim: frame index " + std::to_string(index) + " is negative");
  if (camera < 0 || camera >= num_cameras())
    return InvalidArgumentError("sim: camera " + std::to_string(camera) + " is not in 0.." + std::to_string(num_cameras() - 1));
  impl_->renderer->RenderView(*impl_->Frame(index), camera, true, out, parallel);
  return Status::Ok();
}

Status Studio::RenderMask(int64_t index, int camera, cv::Mat* mask) const {
  if (index < 0) return InvalidArgumentError("sim: frame index " + std::to_string(index) + " is negative");
  if (camera < 0 || camera >= num_cameras())
    return InvalidArgumentError("sim: camera " + std::to_string(camera) + " is not in 0.." + std::to_string(num_cameras() - 1));
  RenderedView view;
  view.mask = *mask;
  impl_->renderer->RenderView(*impl_->Frame(index), camera, false, &view);
  *mask = view.mask;
  return Status::Ok();
}

}  // namespace hullcast::sim
