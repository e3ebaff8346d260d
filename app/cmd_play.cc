// hullcast play --recording DIR [--config F] [--fast] [--loop]: publishes a
// recording on the config's mesh/track/health endpoints (server/player.h) so
// the downstream stages run on it unchanged. Exit 0 at the end (or Ctrl-C),
// 2 on bad options or a recording that does not open.
#include <atomic>
#include <csignal>
#include <iostream>

#include "app/command.h"
#include "app/room.h"
#include "core/config.h"
#include "server/player.h"

namespace hullcast::app {
namespace {

std::atomic<bool> g_stop{false};
void OnSignal(int) { g_stop = true; }

struct PlayArgs {
  std::string config, recording;
  bool fast = false, loop = false;
};

int RunPlay(const PlayArgs& a, const CommandContext& ctx) {
  auto config = LoadRoomConfig(!a.config.empty() ? a.config : ctx.config_path);
  if (!config.ok()) {
    std::cerr << "hullcast play: " << config.status().ToString() << "\n";
    return 2;
  }
  server::PlayerOptions o;
  o.recording_dir = a.recording;
  o.mesh_endpoint = config->endpoints.mesh_pub;
  o.track_endpoint = config->endpoints.track_pub;
  o.health_endpoint = config->endpoints.health_pub;
  o.fast = a.fast;
  o.loop = a.loop;
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  server::Player player(o);
  Status st = player.Open();
  if (st.ok()) st = player.Run(g_stop);
  if (!st.ok()) {
    std::cerr << "hullcast play: " << st.ToString() << "\n";
    return 2;
  }
  const auto& s = player.summary();
  const auto& r = player.recording_summary();
  std::cout << "published " << s.published << " messages (" << s.skipped << " skipped, " << s.read_errors
            << " unreadable); recording: " << r.from_index << " indexed, " << r.recovered << " recovered by scan, "
            << r.corrupt_chunks << " damaged chunk(s)\n";
  return 0;
}

RegisterCommand reg("play", [](CLI::App& root, CommandContext& ctx) {
  auto args = std::make_shared<PlayArgs>();
  auto* sub = root.add_subcommand("play", "publish a recording on the studio's stream endpoints");
  sub->add_option("--recording", args->recording, "recording directory")->required();
  sub->add_option("--config", args->config, "studio config (YAML); default: the embedded room");
  sub->add_flag("--fast", args->fast, "as fast as the sockets accept, instead of real time");
  sub->add_flag("--loop", args->loop, "start again at the end until Ctrl-C");
  sub->callback([args, &ctx] { ctx.exit_code = RunPlay(*args, ctx); });
});

}  // namespace
}  // namespace hullcast::app
