// hullcast record [--config F] --out DIR [--seconds S]: records the mesh,
// track and health streams of the studio config into DIR (server/recorder.h,
// docs/recording.md). Ctrl-C/SIGTERM stop it cleanly (index written); even a
// kill -9 leaves a recording that opens. Exit 0 on success, 2 on bad options
// or setup errors, 1 on a write error.
#include <atomic>
#include <csignal>
#include <iostream>

#include "app/command.h"
#include "app/room.h"
#include "core/config.h"
#include "server/recorder.h"

namespace hullcast::app {
namespace {

std::atomic<bool> g_stop{false};
void OnSignal(int) { g_stop = true; }

struct RecordArgs {
  std::string config, out;
  double seconds = 0;
  uint32_t index_every = 50;
};

int RunRecord(const RecordArgs& a, const CommandContext& ctx) {
  auto config = LoadRoomConfig(!a.config.empty() ? a.config : ctx.config_path);
  if (!config.ok()) {
    std::cerr << "hullcast record: " << config.status().ToString() << "\n";
    return 2;
  }
  server::RecorderOptions o;
  o.mesh_endpoint = config->endpoints.mesh_pub;
  o.track_endpoint = config->endpoints.track_pub;
  o.health_endpoint = config->endpoints.health_pub;
  o.out_dir = a.out;
  o.writer.index_every = a.index_every;
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  server::Recorder recorder(o);
  const Status st = recorder.Run(g_stop, a.seconds);
  const auto& s = recorder.summary();
  std::cout << "recorded " << s.recorded << " messages (" << s.mesh << " mesh, " << s.track << " track, " << s.health
            << " health), " << s.bytes << " bytes into " << a.out << "\n";
  if (st.ok()) return 0;
  std::cerr << "hullcast record: " << st.ToString() << "\n";
  return st.code() == StatusCode::kIoError ? 1 : 2;
}

RegisterCommand reg("record", [](CLI::App& root, CommandContext& ctx) {
  auto args = std::make_shared<RecordArgs>();
  auto* sub = root.add_subcommand("record", "record the mesh/track/health streams into a recording directory");
  sub->add_option("--config", args->config, "studio config (YAML); default: the embedded room");
  sub->add_option("--out", args->out, "recording directory (created; must not hold a recording)")->required();
  sub->add_option("--seconds", args->seconds, "stop after this many seconds (default: until Ctrl-C)");
  sub->add_option("--index-every", args->index_every, "rewrite index.pb every N records (default 50)");
  sub->callback([args, &ctx] { ctx.exit_code = RunRecord(*args, ctx); });
});

}  // namespace
}  // namespace hullcast::app
