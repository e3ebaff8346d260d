// hullcast serve [--config F]: the client gateway (server/gateway.h) from the
// studio config; runs until SIGINT/SIGTERM, then closes clients and exits 0.
#include <atomic>
#include <chrono>
#include <csignal>
#include <iostream>
#include <thread>

#include "app/command.h"
#include "core/config.h"
#include "core/log.h"
#include "server/gateway.h"
#include "simulator/studio.h"

namespace hullcast::app {
namespace {

std::atomic<bool> g_stop{false};
void OnSignal(int) { g_stop = true; }

struct ServeArgs {
  std::string config;
  std::string web_root;
  int http_port = -1;
};

int RunServe(const ServeArgs& a, const CommandContext& ctx) {
  // Before anything can announce the gateway (its start-up log line names the
  // endpoints), so a SIGTERM right after it still shuts down cleanly.
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  const std::string path = !a.config.empty() ? a.config : ctx.config_path;
  auto config = LoadStudioConfig(path);
  if (!config.ok()) {
    std::cerr << "hullcast serve: " << config.status().ToString() << "\n";
    return 2;
  }
  auto options = server::GatewayOptions::FromConfig(config.value());
  if (!options.ok()) {
    std::cerr << "hullcast serve: " << options.status().ToString() << "\n";
    return 2;
  }
  if (!a.web_root.empty()) options.value().web_root = a.web_root;
  if (a.http_port >= 0) options.value().http_port = static_cast<uint16_t>(a.http_port);
  auto gateway = server::Gateway::Start(options.value());
  if (!gateway.ok()) {
    std::cerr << "hullcast serve: " << gateway.status().ToString() << "\n";
    return 1;
  }
  server::Gateway& gw = *gateway.value();
  // Printed first: `hullcast studio` and users wait for this line.
  std::cout << "hullcast serve: viewer " << gw.url() << "  native clients " << gw.client_pub_endpoint()
            << std::endl;
  if (!config.value().calibration.empty()) {
    if (auto st = gw.SetCalibrationFromFile(config.value().room, config.value().calibration); !st.ok())
      Log("server")->warn("calibration '{}' not served: {}", config.value().calibration, st.ToString());
  } else if (config.value().sim.IsDefined() && !config.value().sim.IsNull()) {
    // The simulated room: its rig is a pure function of the sim options, so
    // the viewer can draw the frusta without waiting for a Calibration message.
    auto sim_options = sim::SimOptions::FromYaml(config.value().sim, config.value().source + ": sim");
    if (sim_options.ok()) {
      auto studio = sim::Studio::Create(sim_options.value());
      if (studio.ok()) {
        std::vector<CameraCalibration> cams;
        for (size_t i = 0; i < studio.value()->cameras().size(); ++i)
          cams.push_back({studio.value()->camera_ids()[i], studio.value()->cameras()[i]});
        gw.SetCalibration(config.value().room, cams);
      }
    }
  }
  while (!g_stop.load()) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  gw.Stop();
  const auto c = gw.counters();
  std::cout << "hullcast serve: stopped; mesh frames " << c.mesh_received << ", ws messages " << c.ws_sent
            << " (dropped " << c.ws_dropped << "), malformed " << c.malformed << std::endl;
  return 0;
}

RegisterCommand reg("serve", [](CLI::App& root, CommandContext& ctx) {
  auto args = std::make_shared<ServeArgs>();
  auto* sub = root.add_subcommand("serve", "client gateway: ZeroMQ re-publishing, browser viewer over HTTP/WebSocket, /metrics");
  sub->add_option("--config", args->config, "studio config (YAML); default: the embedded room");
  sub->add_option("--web-root", args->web_root, "viewer files (default: the source tree's server/web)");
  sub->add_option("--http-port", args->http_port, "override endpoints.http's port (0 = ephemeral)");
  sub->callback([args, &ctx] { ctx.exit_code = RunServe(*args, ctx); });
});

}  // namespace
}  // namespace hullcast::app
