// hullcast serve [--config F]: the client gateway (server/gateway.h) and the
// control API (server/control.h: ROUTER on endpoints.control, checked against
// security.control_token; it owns the recorder and forwards learn-background
// requests to the capture daemons on endpoints.capture_control) from the studio
// config. The viewer's record button (/api/record) and /api/control go through
// a DEALER client of that same ROUTER with the configured token
// (server/control_client.h). Runs until SIGINT/SIGTERM, then closes clients
// and exits 0.
#include <atomic>
#include <chrono>
#include <csignal>
#include <ctime>
#include <iostream>
#include <thread>

#include "app/command.h"
#include "app/room.h"
#include "core/config.h"
#include "core/log.h"
#include "server/control.h"
#include "server/control_client.h"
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
  auto config = LoadRoomConfig(path);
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
  // The control API first: a port clash is reported before the gateway
  // announces itself (studio and users wait for that line).
  server::ControlServer control(server::ControlOptions::FromConfig(config.value()));
  if (Status s = control.Open(); !s.ok()) {
    std::cerr << "hullcast serve: control API: " << s.ToString() << "\n";
    return 1;
  }
  std::atomic<bool> control_stop{false};
  Status control_status = Status::Ok();
  std::thread control_thread([&] { control_status = control.Run(control_stop); });
  struct JoinControl {
    std::atomic<bool>& stop;
    std::thread& thread;
    ~JoinControl() {
      stop = true;
      if (thread.joinable()) thread.join();
    }
  } join_control{control_stop, control_thread};

  auto gateway = server::Gateway::Start(options.value());
  if (!gateway.ok()) {
    std::cerr << "hullcast serve: " << gateway.status().ToString() << "\n";
    return 1;
  }
  server::Gateway& gw = *gateway.value();
  server::ControlClientOptions cco;
  cco.endpoint = control.control_endpoint();
  cco.token = config.value().security.control_token;
  auto control_client = std::make_shared<server::ControlClient>(cco);
  if (Status s = control_client->Start(); !s.ok()) {
    std::cerr << "hullcast serve: control client: " << s.ToString() << "\n";
    return 1;
  }
  server::AttachControl(gw, control_client,
                        [dir = options.value().recordings_dir, room = config.value().room] {
                          char stamp[32];
                          const std::time_t now = std::time(nullptr);
                          std::tm utc{};
                          gmtime_r(&now, &utc);
                          std::strftime(stamp, sizeof stamp, "%Y%m%d-%H%M%S", &utc);
                          return dir + "/" + room + "-" + stamp;
                        });
  std::cout << "hullcast serve: control API " << control.control_endpoint() << " (capture commands on "
            << control.capture_command_endpoint() << ")" << std::endl;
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
  // The gateway and control threads do the work; this one only watches for
  // SIGINT/SIGTERM, whose handler sets g_stop (checked every 100 ms).
  while (!g_stop.load()) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  gw.Stop();
  control_client.reset();
  control_stop = true;
  control_thread.join();
  if (!control_status.ok()) Log("server")->error("control API: {}", control_status.ToString());
  const auto cc = control.counters();
  const auto c = gw.counters();
  std::cout << "hullcast serve: stopped; mesh frames " << c.mesh_received << ", ws messages " << c.ws_sent
            << " (dropped " << c.ws_dropped << "), malformed " << c.malformed << "; control requests " << cc.requests
            << " (ok " << cc.ok << ", refused " << cc.refused << ", malformed " << cc.malformed << ")" << std::endl;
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
