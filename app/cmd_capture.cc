// hullcast capture [--config F] [--host H] [--learn-background [--frames K]]:
// the capture daemon of one camera host (issue 5). Runs until SIGINT/SIGTERM.
// With --learn-background the first K frames of every camera (the empty stage)
// become its background model, saved to capture.background_dir, and the daemon
// goes on publishing silhouettes.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <csignal>
#include <iostream>
#include <memory>
#include <thread>

#include "app/command.h"
#include "app/room.h"
#include "capture/capture_daemon.h"
#include "core/log.h"

namespace hullcast::app {
namespace {

std::atomic<bool> g_stop{false};
void OnSignal(int) { g_stop = true; }

struct CaptureArgs {
  std::string config;
  std::string host;
  bool learn = false;
  int frames = 0;
  std::string background_dir;
};

int Run(const CaptureArgs& a, const CommandContext& ctx) {
  const std::string path = !a.config.empty() ? a.config : ctx.config_path;
  // The endpoints as this capture host sees them (hosts[].endpoints), CURVE when keyed.
  auto config = LoadRoomConfig(path, a.host);
  if (!config.ok()) {
    std::cerr << "hullcast capture: " << config.status().ToString() << "\n";
    return 2;
  }
  auto options = capture::CaptureOptions::FromConfig(*config);
  if (!options.ok()) {
    std::cerr << "hullcast capture: " << options.status().ToString() << "\n";
    return 2;
  }
  if (!a.background_dir.empty()) options->background_dir = a.background_dir;
  if (a.frames > 0) options->learn_frames = a.frames;
  if (Status s = options->Validate(); !s.ok()) {
    std::cerr << "hullcast capture: " << s.ToString() << "\n";
    return 2;
  }
  auto daemon = capture::CaptureDaemon::Create(*config, a.host, *options);
  if (!daemon.ok()) {
    std::cerr << "hullcast capture: " << daemon.status().ToString() << "\n";
    return 2;
  }
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  if (a.learn) (*daemon)->RequestLearn({}, options->learn_frames);
  if (Status s = (*daemon)->Start(); !s.ok()) {
    std::cerr << "hullcast capture: " << s.ToString() << "\n";
    return 1;
  }
  std::cout << "capture: publishing on " << (*daemon)->capture_endpoint() << ", health on "
            << (*daemon)->health_endpoint() << std::endl;
  // The signal handler only sets a flag; poll it (a short period keeps the
  // shutdown prompt without busy waiting).
  while (!g_stop.load()) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  (*daemon)->Stop();
  Log("capture")->info("capture: stopped");
  return 0;
}

RegisterCommand reg("capture", [](CLI::App& root, CommandContext& ctx) {
  auto args = std::make_shared<CaptureArgs>();
  auto* sub = root.add_subcommand("capture", "capture daemon: cameras -> silhouettes on the capture endpoint");
  sub->add_option("--config", args->config, "studio config (YAML); default: the embedded room");
  sub->add_option("--host", args->host, "run the cameras of this capture host (default: every camera)");
  sub->add_flag("--learn-background", args->learn, "learn each camera's background from its first K frames (empty stage)");
  sub->add_option("--frames", args->frames, "K for --learn-background (default capture.learn_frames)")
      ->check(CLI::Range(2, 10000));
  sub->add_option("--background-dir", args->background_dir, "where background models are saved/loaded (default capture.background_dir)");
  sub->callback([args, &ctx] { ctx.exit_code = Run(*args, ctx); });
});

}  // namespace
}  // namespace hullcast::app
