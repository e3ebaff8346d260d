// CPU per frame of one recon worker on the latency bench's room (issue 6,
// acceptance 7: the recon half of trigger-to-browser): 8 cameras 320×240,
// the simulated handshake, the views as capture publishes them (contours +
// JPEG, tests/bench/latency/replay_views.h). On the live 2-core machine a
// worker gets about one core shared with the rest of the room, so its wall
// time there follows its CPU time here: the figure is the thread CPU of
// Worker::Process, serial (EPVH and colour without oneTBB), per frame.
//
// Printed: the whole frame (EPVH + colour + geometry out) beside the baseline
// run in the same process, the same frames with `colour: false` (EPVH and
// geometry alone), so the ratio is what finishing adds; and the colour
// stage's own parts (the 8 JPEG decodes, the visibility + median pass).
//
// Usage: worker_bench [--frames N] [--repeats R] [--width W --height H] [--decode-scale S]
#include <time.h>

#include <algorithm>
#include <cstdlib>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <yaml-cpp/yaml.h>

#include "core/clock.h"
#include "proto/convert.h"
#include "recon/finishing.h"
#include "recon/worker.h"
#include "tests/bench/latency/replay_views.h"

using namespace hullcast;

namespace {

double ThreadCpuMs() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

struct Stats {
  std::vector<double> v;
  double Pct(double q) const {
    if (v.empty()) return 0;
    std::vector<double> s = v;
    std::sort(s.begin(), s.end());
    return s[std::min(s.size() - 1, static_cast<size_t>(q * (s.size() - 1) + 0.5))];
  }
  double Mean() const {
    double t = 0;
    for (double x : v) t += x;
    return v.empty() ? 0 : t / v.size();
  }
};

void Print(const char* what, const Stats& s) {
  std::printf("  %-44s p50 %7.2f  p99 %7.2f  mean %7.2f ms  (n %zu)\n", what, s.Pct(0.5), s.Pct(0.99), s.Mean(),
              s.v.size());
}

// A complete ViewSet of room frame `id` from one rendered frame's views.
v1::ViewSet MakeSet(const std::vector<v1::SilhouetteFrame>& views, uint64_t id) {
  v1::ViewSet set;
  set.set_schema_version(proto::kSchemaVersion);
  set.set_frame_id(id);
  for (const auto& v : views) {
    v1::SilhouetteFrame* out = set.add_views();
    *out = v;
    out->set_frame_id(id);
    set.add_expected_camera_ids(v.camera_id());
  }
  set.set_assembled_wall_ns(WallNanos());
  return set;
}

struct RunResult {
  Stats cpu, wall;
  std::vector<std::string> colours;  // per frame, MeshFrame.colors
  size_t built = 0, coloured = 0, vertices = 0;
};

RunResult RunWorker(const bench::ReplayRoom& room, bool colour, int decode_scale, int repeats) {
  recon::WorkerOptions o;
  o.colour_decode_scale = decode_scale;
  o.epvh.parallel = false;
  o.colour = colour;
  o.colour_options.parallel = false;
  auto worker = recon::Worker::Create(room.cameras, o);
  RunResult out;
  if (!worker.ok()) {
    std::fprintf(stderr, "worker_bench: %s\n", worker.status().ToString().c_str());
    return out;
  }
  uint64_t id = 1;
  for (int r = 0; r < repeats; ++r) {
    for (const auto& views : room.frames) {
      const v1::ViewSet set = MakeSet(views, id++);
      const double c0 = ThreadCpuMs();
      Stopwatch sw;
      auto mesh = worker->Process(set);
      const double wall = sw.ElapsedMs(), cpu = ThreadCpuMs() - c0;
      if (!mesh.ok()) {
        std::fprintf(stderr, "worker_bench: frame %llu: %s\n", static_cast<unsigned long long>(set.frame_id()),
                     mesh.status().ToString().c_str());
        continue;
      }
      out.cpu.v.push_back(cpu);
      out.wall.v.push_back(wall);
      ++out.built;
      out.vertices += mesh->vertices_size() / 3;
      if (!mesh->colors().empty()) ++out.coloured;
      out.colours.push_back(mesh->colors());
    }
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  int frames = 60, repeats = 2, width = 320, height = 240, decode_scale = 1;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--frames")) frames = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--repeats")) repeats = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--width")) width = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--height")) height = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--decode-scale")) decode_scale = std::atoi(argv[i + 1]);
    else {
      std::fprintf(stderr, "usage: worker_bench [--frames N] [--repeats R] [--width W --height H] [--decode-scale S]\n");
      return 2;
    }
  }
  if (frames < 1 || repeats < 1) return 2;
  // The latency bench's sim: section (tests/bench/latency/latency_bench.cc RoomYaml).
  YAML::Node sim = YAML::Load("{motion: handshake, seed: 7, num_cameras: 8, layout: ring, width: " +
                              std::to_string(width) + ", height: " + std::to_string(height) +
                              ", frame_rate: 25, empty_frames: 50}");
  Stopwatch render;
  auto room = bench::RenderReplaySim(sim, "worker_bench: sim", frames);
  if (!room.ok()) {
    std::fprintf(stderr, "worker_bench: %s\n", room.status().ToString().c_str());
    return 1;
  }
  std::printf("worker bench: 8 cameras %dx%d, %d frames x %d repeats, serial worker (thread CPU); rendered in %.1f s\n",
              width, height, frames, repeats, render.ElapsedMs() * 1e-3);

  // The colour stage's parts on the same frames: the decodes (cv::imdecode of
  // the whole image, as before the cropped decode, then DecodeColourView as
  // the worker calls it), then visibility + median.
  Stats imdecode, decode, visibility, scene;
  double ray_count = 0;
  {
    recon::WorkerOptions o;
    o.epvh.parallel = false;
    o.colour = false;
    auto worker = recon::Worker::Create(room->cameras, o);
    recon::ColourOptions co;
    co.parallel = false;
    for (const auto& views : room->frames) {
      auto frame = worker->Process(MakeSet(views, 1));
      if (!frame.ok()) continue;
      auto mesh = proto::MeshFromProto(*frame);
      if (!mesh.ok()) continue;
      double c0 = ThreadCpuMs();
      for (const auto& v : views) {
        const cv::Mat bytes(1, static_cast<int>(v.jpeg().size()), CV_8U, const_cast<char*>(v.jpeg().data()));
        (void)cv::imdecode(bytes, cv::IMREAD_UNCHANGED);
      }
      imdecode.v.push_back(ThreadCpuMs() - c0);
      c0 = ThreadCpuMs();
      std::vector<Camera> cameras;
      std::vector<cv::Mat> images;
      for (size_t c = 0; c < views.size(); ++c) {
        auto silhouette = proto::SilhouetteFromProto(views[c]);
        if (!silhouette.ok()) continue;
        const Camera& cam = room->cameras[c].camera;
        recon::ColourDecodeOptions d;
        d.scale = decode_scale;
        d.region = recon::SilhouetteBox(*silhouette, o.colour_crop_margin_px, cam.width, cam.height);
        auto view = recon::DecodeColourView(views[c].jpeg(), 1, cam, d);
        if (!view.ok()) continue;
        cameras.push_back(view->camera);
        images.push_back(view->image);
      }
      decode.v.push_back(ThreadCpuMs() - c0);
      c0 = ThreadCpuMs();
      auto s = recon::ColourVertices(*mesh, cameras, images, co);
      if (!s.ok()) continue;
      visibility.v.push_back(ThreadCpuMs() - c0);
      scene.v.push_back(s->ms_scene);
      ray_count += s->rays;
    }
  }

  const RunResult with = RunWorker(*room, true, decode_scale, repeats);
  const RunResult base = RunWorker(*room, false, decode_scale, repeats);
  std::printf("frames built %zu (coloured %zu), %.0f vertices per mesh\n", with.built, with.coloured,
              with.built ? double(with.vertices) / with.built : 0.0);
  Print("worker, whole frame (thread CPU)", with.cpu);
  Print("worker, whole frame (wall)", with.wall);
  Print("baseline: worker without colour (thread CPU)", base.cpu);
  Print("  colour: 8 JPEG decodes, cv::imdecode whole", imdecode);
  Print("  colour: 8 JPEG decodes, cropped (thread CPU)", decode);
  Print("  colour: visibility + median (thread CPU)", visibility);
  Print("    of which normals + Embree scene (wall)", scene);
  std::printf("  %.0f occlusion rays per frame\n", visibility.v.empty() ? 0.0 : ray_count / visibility.v.size());
  if (decode_scale != 1) {
    // What the reduced decode does to the colours: the same frames at full size.
    const RunResult full = RunWorker(*room, true, 1, 1);
    double diff = 0;
    size_t n = 0, within = 0;
    for (size_t f = 0; f < std::min(full.colours.size(), with.colours.size()); ++f) {
      const std::string &a = full.colours[f], &b = with.colours[f];
      if (a.size() != b.size()) continue;
      for (size_t i = 0; i < a.size(); ++i) {
        const int d = std::abs(int(uint8_t(a[i])) - int(uint8_t(b[i])));
        diff += d;
        within += d <= 10;
        ++n;
      }
    }
    Print("full-size decode (thread CPU)", full.cpu);
    std::printf("  colours at decode scale %d vs full size: mean |difference| %.2f levels, %.1f %% within 10 levels\n",
                decode_scale, n ? diff / n : 0.0, n ? 100.0 * within / n : 0.0);
  }
  const double m = with.cpu.Mean(), b = base.cpu.Mean();
  std::printf("figure: %.2f ms CPU per frame (p99 %.2f), baseline without colour %.2f ms: ratio %.2fx; "
              "at 25 fps one worker needs %.0f %% of a core\n",
              m, with.cpu.Pct(0.99), b, b > 0 ? m / b : 0.0, m * 25 / 10);
  return with.built > 0 ? 0 : 1;
}
