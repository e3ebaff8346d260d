// hullcast monitor --endpoint E [--topic T] [--count N] [--json] [--timeout S] [--config F]
// (DESIGN.md §5): per-stream fps, latency percentiles and message sizes
// (server/monitor.h). Exit 0 after --count messages or Ctrl-C; 2 on a bad
// endpoint or options; 3 when --timeout passes without a message. With
// --config, the room's CURVE keys apply (a room spread over hosts encrypts
// every stream; app/room.h).
#include <atomic>
#include <csignal>
#include <iostream>

#include "app/command.h"
#include "app/room.h"
#include "server/monitor.h"

namespace hullcast::app {
namespace {

std::atomic<bool> g_stop{false};
void OnSignal(int) { g_stop = true; }

struct MonitorArgs {
  std::string endpoint;
  std::vector<std::string> topics;
  uint64_t count = 0;
  bool json = false;
  double timeout_s = 0;
  std::string config;
};

int RunMonitorCommand(const MonitorArgs& a) {
  if (!a.config.empty()) {
    if (auto room = LoadRoomConfig(a.config); !room.ok()) {
      std::cerr << "hullcast monitor: " << room.status().ToString() << "\n";
      return 2;
    }
  }
  server::MonitorOptions o;
  o.endpoint = a.endpoint;
  o.topics = a.topics;
  o.count = a.count;
  o.json = a.json;
  o.timeout = std::chrono::milliseconds(static_cast<int64_t>(a.timeout_s * 1000));
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  const Status st = server::RunMonitor(o, std::cout, g_stop);
  if (st.ok()) return 0;
  std::cerr << "hullcast monitor: " << st.ToString() << "\n";
  return st.code() == StatusCode::kDeadlineExceeded ? 3 : 2;
}

RegisterCommand reg("monitor", [](CLI::App& root, CommandContext& ctx) {
  auto args = std::make_shared<MonitorArgs>();
  auto* sub = root.add_subcommand("monitor", "per-stream fps, latency percentiles and message sizes of a ZeroMQ endpoint");
  sub->add_option("--endpoint", args->endpoint, "ZeroMQ PUB endpoint to subscribe to, e.g. tcp://127.0.0.1:7200")
      ->required();
  sub->add_option("--topic", args->topics, "topic prefix to subscribe to (repeatable; default: every topic)");
  sub->add_option("--count", args->count, "exit 0 after this many messages (default: run until Ctrl-C)");
  sub->add_flag("--json", args->json, "one JSON line per message instead of one line per second per stream");
  sub->add_option("--timeout", args->timeout_s, "fail (exit 3) when no message arrives for this many seconds (0 = wait)");
  sub->add_option("--config", args->config, "studio config whose security: keys apply (CURVE rooms)");
  sub->callback([args, &ctx] { ctx.exit_code = RunMonitorCommand(*args); });
});

}  // namespace
}  // namespace hullcast::app
