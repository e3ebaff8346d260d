// hullcast track [--config F]: the live tracking service (issue 7,
// tracking/track_service.h). SUB to the recon sequencer's meshes (mesh_pub,
// topic "mesh"), PUB one TrackFrame per MeshFrame on track_pub (topic
// "track"). Runs until SIGINT/SIGTERM; exit 0 on a clean stop, 2 on a bad
// config or endpoint, 1 on a transport failure.
#include <atomic>
#include <csignal>
#include <iostream>
#include <memory>
#include <string>

#include "app/command.h"
#include "app/room.h"
#include "core/config.h"
#include "core/log.h"
#include "tracking/track_service.h"

namespace hullcast::app {
namespace {

std::atomic<bool> g_stop{false};
void OnSignal(int) { g_stop = true; }

struct TrackArgs {
  std::string config;
  std::string mesh_endpoint;   // overrides endpoints.mesh_pub
  std::string track_endpoint;  // overrides endpoints.track_pub
};

int Run(const TrackArgs& a, const CommandContext& ctx) {
  const std::string path = !a.config.empty() ? a.config : ctx.config_path;
  auto config = LoadRoomConfig(path);
  if (!config.ok()) {
    std::cerr << "hullcast track: " << config.status().ToString() << "\n";
    return 2;
  }
  auto options = tracking::TrackServiceOptions::FromConfig(*config);
  if (!options.ok()) {
    std::cerr << "hullcast track: " << options.status().ToString() << "\n";
    return 2;
  }
  if (!a.mesh_endpoint.empty()) options->mesh_endpoint = a.mesh_endpoint;
  if (!a.track_endpoint.empty()) options->track_endpoint = a.track_endpoint;
  // Handlers first: a stop requested while the sockets open is still clean.
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  auto service = tracking::TrackService::Create(*options);
  if (!service.ok()) {
    std::cerr << "hullcast track: " << service.status().ToString() << "\n";
    return 2;
  }
  if (Status s = (*service)->Run(g_stop); !s.ok()) {
    std::cerr << "hullcast track: " << s.ToString() << "\n";
    return 1;
  }
  return 0;
}

RegisterCommand reg("track", [](CLI::App& root, CommandContext& ctx) {
  auto args = std::make_shared<TrackArgs>();
  auto* sub = root.add_subcommand("track", "live tracking: MeshFrames -> coherent segments -> TrackFrames");
  sub->add_option("--config", args->config, "studio config (YAML); default: the embedded room");
  sub->add_option("--mesh", args->mesh_endpoint, "mesh SUB endpoint (default endpoints.mesh_pub, connects)");
  sub->add_option("--track", args->track_endpoint, "track PUB endpoint (default endpoints.track_pub, binds)");
  sub->callback([args, &ctx] { ctx.exit_code = Run(*args, ctx); });
});

}  // namespace
}  // namespace hullcast::app
