// hullcast sim: the synthetic studio (issue 3). `--out DIR` writes a dataset
// with exact ground truth (simulator/dataset.h); `--serve` serves every camera as
// a GigE Vision device on loopback (simulator/gv_server.h); `--sheet PNG` writes
// a contact sheet of one frame (every camera tiled), as in the README.
#include <atomic>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <string>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "app/command.h"
#include "core/clock.h"
#include "core/config.h"
#include "core/log.h"
#include "simulator/dataset.h"
#include "simulator/gv_server.h"
#include "simulator/fault.h"
#include "simulator/studio.h"

namespace hullcast::app {
namespace {

std::atomic<bool> g_stop{false};
void OnSignal(int) { g_stop = true; }

struct SimArgs {
  std::string config;
  std::string out;
  bool serve = false;
  int64_t frames = -1;  // -1: 60 for --out, unlimited for --serve
  int64_t first = 0;
  std::string motion;
  int64_t seed = -1;
  bool no_images = false;
  std::string sheet;
  int sheet_width = 1280;
  std::string write_config;
  std::string trigger_log;
};

// Tiles every camera's view of one frame into a grid `width` pixels wide.
cv::Mat ContactSheet(const std::vector<sim::RenderedView>& views, int width) {
  const int n = static_cast<int>(views.size());
  const int cols = n <= 2 ? n : (n <= 4 ? 2 : (n <= 9 ? (n <= 6 ? 3 : 4) : 4));
  const int rows = (n + cols - 1) / cols;
  const int tw = width / cols;
  const int th = tw * views[0].rgb.rows / views[0].rgb.cols;
  cv::Mat sheet(rows * th, cols * tw, CV_8UC3, cv::Scalar(20, 20, 20));
  for (int i = 0; i < n; ++i) {
    cv::Mat bgr, small;
    cv::cvtColor(views[i].rgb, bgr, cv::COLOR_RGB2BGR);
    cv::resize(bgr, small, cv::Size(tw, th), 0, 0, cv::INTER_AREA);
    // 6 bits per channel: sensor noise would otherwise make the PNG large (docs images stay ≤ 300 KB).
    small &= cv::Scalar(0xFC, 0xFC, 0xFC);
    small.copyTo(sheet(cv::Rect((i % cols) * tw, (i / cols) * th, tw, th)));
    char label[16];
    std::snprintf(label, sizeof(label), "cam%02d", i);
    cv::putText(sheet, label, cv::Point((i % cols) * tw + 6, (i / cols) * th + 18), cv::FONT_HERSHEY_SIMPLEX, 0.5,
                cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
  }
  return sheet;
}

int Run(const SimArgs& a, const CommandContext& ctx) {
  auto log = Log("sim");
  const std::string config_path = !a.config.empty() ? a.config : ctx.config_path;
  auto config = LoadStudioConfig(config_path);
  if (!config.ok()) {
    std::cerr << "hullcast sim: " << config.status().ToString() << "\n";
    return 2;
  }
  auto options = sim::SimOptions::FromYaml(config->sim, config->source + ": sim");
  if (!options.ok()) {
    std::cerr << "hullcast sim: " << options.status().ToString() << "\n";
    return 2;
  }
  // Lighting faults (flicker, shadow strength) are the renderer's: applied to
  // the studio options before the scene is built, for --out and --serve alike.
  auto faults = sim::FaultOptions::FromYaml(config->sim, config->source + ": sim");
  if (!faults.ok()) {
    std::cerr << "hullcast sim: " << faults.status().ToString() << "\n";
    return 2;
  }
  sim::ApplyRendererFaults(*faults, &*options);
  // The empty-stage opening (sim.empty_frames) is what a live room serves its
  // capture hosts to learn backgrounds; datasets and contact sheets show the
  // performance from its first instant, so frame i keeps meaning instant i.
  if (!a.serve) options->empty_frames = 0;
  if (!a.motion.empty()) options->motion = a.motion;
  if (a.seed >= 0) options->seed = static_cast<uint64_t>(a.seed);
  if (Status st = options->Validate(); !st.ok()) {
    std::cerr << "hullcast sim: " << st.ToString() << "\n";
    return 2;
  }
  auto studio = sim::Studio::Create(*options);
  if (!studio.ok()) {
    std::cerr << "hullcast sim: " << studio.status().ToString() << "\n";
    return 1;
  }
  const sim::Studio& s = **studio;

  if (!a.sheet.empty()) {
    auto frame = s.Render(a.first, true, false);
    if (!frame.ok()) {
      std::cerr << "hullcast sim: " << frame.status().ToString() << "\n";
      return 1;
    }
    const cv::Mat sheet = ContactSheet(frame->views, a.sheet_width);
    if (!cv::imwrite(a.sheet, sheet, {cv::IMWRITE_PNG_COMPRESSION, 9})) {
      std::cerr << "hullcast sim: " << a.sheet << ": cannot write PNG\n";
      return 1;
    }
    std::cout << "contact sheet of frame " << a.first << " (" << options->motion << ") -> " << a.sheet << "\n";
    if (a.out.empty() && !a.serve) return 0;
  }

  if (!a.out.empty()) {
    sim::DatasetOptions d;
    d.dir = a.out;
    d.first_frame = a.first;
    d.frames = a.frames < 0 ? 60 : a.frames;
    d.images = !a.no_images;
    sim::DatasetSummary summary;
    Stopwatch sw;
    if (Status st = sim::WriteDataset(s, d, &summary); !st.ok()) {
      std::cerr << "hullcast sim: " << st.ToString() << "\n";
      return 1;
    }
    std::cout << "dataset " << a.out << ": " << summary.ToString() << " (" << static_cast<int>(sw.ElapsedMs())
              << " ms)\n";
    return 0;
  }

  // --serve
  auto serve = sim::ServeOptions::FromConfig(*config);
  if (!serve.ok()) {
    std::cerr << "hullcast sim: " << serve.status().ToString() << "\n";
    return 2;
  }
  serve->first_frame = a.first;
  if (!a.write_config.empty()) serve->config_out = a.write_config;
  if (!a.trigger_log.empty()) serve->trigger_log = a.trigger_log;
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  sim::ServeReport report;
  if (Status st = sim::ServeCameras(s, *serve, &g_stop, &report, a.frames < 0 ? 0 : a.frames); !st.ok()) {
    std::cerr << "hullcast sim: " << st.ToString() << "\n";
    return 1;
  }
  std::cout << report.ToString() << "\n";
  return 0;
}

RegisterCommand reg("sim", [](CLI::App& root, CommandContext& ctx) {
  auto args = std::make_shared<SimArgs>();
  auto* sub = root.add_subcommand("sim", "synthetic studio: write a dataset with ground truth, or serve GigE Vision cameras");
  sub->add_option("--config", args->config, "studio config (YAML); default: the embedded room");
  auto* out = sub->add_option("--out", args->out, "write a dataset to this directory");
  auto* serve = sub->add_flag("--serve", args->serve, "serve every camera as a GigE Vision device on loopback");
  out->excludes(serve);
  sub->add_option("--frames", args->frames, "number of frames (default 60 with --out; with --serve 0 = until Ctrl-C)");
  sub->add_option("--first", args->first, "first frame index (default 0)");
  sub->add_option("--motion", args->motion, "walk | dance | handshake | enter_exit | juggle | spin (overrides sim.motion)");
  sub->add_option("--seed", args->seed, "seed (overrides sim.seed)");
  sub->add_flag("--no-images", args->no_images, "dataset without PNGs (truth meshes and parts only)");
  sub->add_option("--sheet", args->sheet, "write a contact sheet PNG of frame --first (every camera tiled)");
  sub->add_option("--sheet-width", args->sheet_width, "contact sheet width in pixels (default 1280)");
  sub->add_option("--write-config", args->write_config, "--serve: write the studio config of the served cameras here");
  sub->add_option("--trigger-log", args->trigger_log, "--serve: JSON Lines record of every trigger and frame");
  sub->callback([args, &ctx, sub] {
    if (args->out.empty() && !args->serve && args->sheet.empty()) {
      std::cerr << "hullcast sim: one of --out DIR, --serve or --sheet PNG is required\n" << sub->help();
      ctx.exit_code = 2;
      return;
    }
    ctx.exit_code = Run(*args, ctx);
  });
});

}  // namespace
}  // namespace hullcast::app
