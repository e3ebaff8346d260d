// hullcast studio [--config F] [--frames N]: every daemon of the room as its own
// process on loopback (sim --serve, capture, the recon roles — assembler, one
// process per worker, sequencer —, track, serve) from one config, supervised
// (restart with backoff, logs prefixed per process, clean shutdown on Ctrl-C);
// prints the viewer URL once the gateway answers. `--state-file F` keeps a JSON
// list of the daemons' pids and restarts (app/supervisor.h).
//
// Restarts: a recon worker is one process per worker so that losing one costs
// only the frames it held (the assembler gives frames to the other workers meanwhile).
// A restarted capture daemon reuses the background models its first run
// learnt from the empty stage (capture.background_dir): relearning from the
// live stage would take the performers into the background.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <regex>

#include "app/command.h"
#include "app/room.h"
#include "app/supervisor.h"
#include "capture/capture_daemon.h"
#include "core/clock.h"
#include "core/config.h"
#include "core/log.h"
#include "core/transport.h"
#include "recon/recon_daemon.h"

namespace hullcast::app {
namespace {

std::atomic<bool> g_stop{false};
void OnSignal(int) { g_stop = true; }

struct StudioArgs {
  std::string config;
  int64_t frames = 0;
  double timeout_s = 0;
  bool print_config = false;
  std::vector<std::string> without;
  std::string state_file;
};

bool HasCommand(const std::string& name) {
  for (const auto& c : Commands()) {
    if (c.name == name) return true;
  }
  return false;
}

// True once something accepts TCP connections on host:port (the gateway is up).
bool TcpAnswers(const std::string& host, int port) {
  const int fd = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return false;
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<uint16_t>(port));
  const bool ok = inet_pton(AF_INET, host.c_str(), &addr.sin_addr) == 1 &&
                  connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) == 0;
  close(fd);
  return ok;
}

constexpr const char* kNice = "/usr/bin/nice";
constexpr int kTrackNice = 5;  // CFS weight 335 against 1024 at nice 0

int RunStudio(const StudioArgs& a, const CommandContext& ctx) {
  const std::string path = !a.config.empty() ? a.config : ctx.config_path;
  if (a.print_config) {
    if (path.empty()) {
      std::cout << DefaultStudioYaml();
      return 0;
    }
    std::ifstream in(path);
    std::cout << in.rdbuf();
    return in ? 0 : 2;
  }
  auto config = LoadRoomConfig(path);  // its own mesh SUB (--frames) speaks CURVE in a keyed room
  if (!config.ok()) {
    std::cerr << "hullcast studio: " << config.status().ToString() << "\n";
    return 2;
  }
  const StudioConfig& room = config.value();
  const std::string self = SelfExecutable();
  std::vector<std::string> config_args;
  if (!path.empty()) config_args = {"--config", path};

  auto skip = [&](const std::string& name) {
    return std::find(a.without.begin(), a.without.end(), name) != a.without.end();
  };
  std::vector<ChildSpec> children;
  auto argv_of = [&](const std::vector<std::string>& args) {
    std::vector<std::string> argv = {self};
    argv.insert(argv.end(), args.begin(), args.end());
    argv.insert(argv.end(), config_args.begin(), config_args.end());
    return argv;
  };
  // `group` is what --without names ("recon" leaves out every recon role).
  auto add = [&](const std::string& name, const std::string& group, std::vector<std::string> args) -> ChildSpec* {
    if (skip(group)) return nullptr;
    if (!HasCommand(args[0])) {
      Log("studio")->warn("'hullcast {}' is not part of this build; the room runs without it", args[0]);
      return nullptr;
    }
    children.push_back(ChildSpec{name, argv_of(args), {}});
    return &children.back();
  };
  auto recon_options = recon::ReconOptions::FromConfig(room);
  if (!recon_options.ok()) {
    std::cerr << "hullcast studio: " << recon_options.status().ToString() << "\n";
    return 2;
  }
  auto capture_options = capture::CaptureOptions::FromConfig(room);
  if (!capture_options.ok()) {
    std::cerr << "hullcast studio: " << capture_options.status().ToString() << "\n";
    return 2;
  }
  children.reserve(8 + static_cast<size_t>(recon_options->workers));
  // Order matters only for start-up noise: producers of each socket's peer
  // first. Shutdown runs in reverse.
  if (room.sim.IsDefined() && !room.sim.IsNull() && room.sim.size() > 0) add("sim", "sim", {"sim", "--serve"});
  add("serve", "serve", {"serve"});
  add("recon-sequencer", "recon", {"recon", "--role", "sequencer"});
  add("recon-assembler", "recon", {"recon", "--role", "assembler"});
  for (int i = 0; i < recon_options->workers; ++i)
    add("recon-worker-" + std::to_string(i), "recon", {"recon", "--role", "worker", "--workers", "1"});
  if (ChildSpec* track = add("track", "track", {"track"}); track && access(kNice, X_OK) == 0) {
    // Tracking is off the viewer's path (the gateway subscribes to the mesh
    // stream itself) and costs more CPU per frame than a recon worker; on a
    // host shared with recon and the gateway it yields to them, so a frame's
    // reconstruction does not wait behind a tracking step (issue 6, item 7:
    // trigger-to-browser latency). It still gets every idle cycle. nice(1)
    // execs the daemon, so the pid the supervisor watches is the daemon's.
    std::vector<std::string> argv = {kNice, "-n", std::to_string(kTrackNice)};
    argv.insert(argv.end(), track->argv.begin(), track->argv.end());
    track->argv = std::move(argv);
  }
  // A simulated room opens on an empty stage (sim.empty_frames): the capture
  // daemon learns its background from the first capture.learn_frames of it.
  // Only the first start does: a restart loads the models it saved.
  const bool learn_first = room.sim.IsMap() && room.sim["empty_frames"] && room.sim["empty_frames"].as<int>(0) > 0;
  std::vector<std::string> capture_args = {"capture"};
  if (learn_first) capture_args.push_back("--learn-background");
  if (ChildSpec* capture = add("capture", "capture", capture_args); capture && learn_first) {
    const auto studio_start = std::filesystem::file_time_type::clock::now();
    capture->restart_argv = [argv_of, studio_start, &room, dir = capture_options->background_dir] {
      // Every camera's model saved by this session's first capture run: reuse.
      // Otherwise (it died while still learning) a model from an earlier
      // session may not fit this room: learn again, from the stage as it is now.
      std::vector<std::string> missing;
      for (const auto& cam : room.cameras) {
        const std::filesystem::path p = std::filesystem::path(dir) / (cam.id + ".hcbg");
        std::error_code ec;
        const auto written = std::filesystem::last_write_time(p, ec);
        if (ec || written < studio_start) missing.push_back(cam.id);
      }
      if (missing.empty()) {
        Log("studio")->info("capture restart: reusing the background models in {}", dir);
        return argv_of({"capture"});
      }
      Log("studio")->warn("capture restart: {} of {} cameras have no background model from this session (first: {}); "
                          "learning from the live stage",
                          missing.size(), room.cameras.size(), missing.front());
      return argv_of({"capture", "--learn-background"});
    };
  }

  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  std::signal(SIGPIPE, SIG_IGN);

  // Count mesh frames on the recon output (for --frames and progress lines).
  transport::SocketOptions sub_options;
  sub_options.subscriptions = {"mesh"};
  auto mesh_sub = transport::Connect(zmq::socket_type::sub, room.endpoints.mesh_pub, sub_options);
  if (!mesh_sub.ok()) {
    std::cerr << "hullcast studio: " << mesh_sub.status().ToString() << "\n";
    return 2;
  }

  SupervisorOptions supervisor_options;
  supervisor_options.state_file = a.state_file;
  Supervisor supervisor(supervisor_options);
  if (Status s = supervisor.Start(children); !s.ok()) {
    std::cerr << "hullcast studio: " << s.ToString() << "\n";
    supervisor.Shutdown();
    return 1;
  }

  std::smatch m;
  static const std::regex kHttp(R"(^http://([0-9.]+):(\d+))");
  std::string host = "127.0.0.1";
  int port = 8080;
  if (std::regex_search(room.endpoints.http, m, kHttp)) {
    host = m[1];
    port = std::stoi(m[2]);
  }
  bool url_printed = !HasCommand("serve") || skip("serve");
  int64_t frames = 0;
  int64_t last_report_ns = MonotonicNanos();
  int64_t last_probe_ns = 0;
  int64_t frames_at_report = 0;
  const int64_t started_ns = MonotonicNanos();
  int exit_code = 0;
  while (!g_stop) {
    supervisor.Poll(20);
    for (;;) {
      auto r = transport::TryReceive(mesh_sub.value());
      if (!r.ok() || !r.value().has_value()) break;
      ++frames;
    }
    const int64_t now = MonotonicNanos();
    if (!url_printed && now - last_probe_ns > 200'000'000) {
      last_probe_ns = now;
      if (TcpAnswers(host, port)) {
        std::cout << "viewer: http://" << host << ":" << port << "/" << std::endl;
        url_printed = true;
      }
    }
    if (now - last_report_ns >= 5'000'000'000) {
      const double fps = (frames - frames_at_report) * 1e9 / static_cast<double>(now - last_report_ns);
      Log("studio")->info("{} mesh frames ({:.1f} fps), {} restarts", frames, fps, supervisor.total_restarts());
      last_report_ns = now;
      frames_at_report = frames;
    }
    if (a.frames > 0 && frames >= a.frames) break;
    if (a.timeout_s > 0 && (now - started_ns) * 1e-9 > a.timeout_s) {
      Log("studio")->error("--timeout {} s reached after {} mesh frames", a.timeout_s, frames);
      exit_code = 3;
      break;
    }
  }
  supervisor.Shutdown();
  std::cout << "studio: " << frames << " mesh frames, " << supervisor.total_restarts() << " restarts" << std::endl;
  return exit_code;
}

RegisterCommand reg("studio", [](CLI::App& root, CommandContext& ctx) {
  auto args = std::make_shared<StudioArgs>();
  auto* sub = root.add_subcommand("studio", "the whole room: sim --serve, capture, recon, track, serve as supervised processes; prints the viewer URL");
  sub->add_option("--config", args->config, "studio config (YAML); default: the embedded simulated 8-camera room");
  sub->add_option("--frames", args->frames, "stop after this many mesh frames (default: run until Ctrl-C)");
  sub->add_option("--timeout", args->timeout_s, "give up after this many seconds (exit 3)");
  sub->add_option("--without", args->without, "leave out these daemons (sim, capture, recon, track, serve)");
  sub->add_option("--state-file", args->state_file, "keep a JSON list of the daemons (name, pid, restarts) here");
  sub->add_flag("--print-config", args->print_config, "print the config the room would run and exit");
  sub->callback([args, &ctx] { ctx.exit_code = RunStudio(*args, ctx); });
});

}  // namespace
}  // namespace hullcast::app
