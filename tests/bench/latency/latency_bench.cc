// Trigger-to-browser latency of the live room (issue 6, acceptance 7: p99 <= 60 ms
// for 8 cameras at 25 fps on this machine).
//
// Spawns the real room, `hullcast studio` (sim --serve, capture, recon, track,
// serve as separate processes) from a config with its own ports (18100+) and
// loopback addresses (127.0.0.40-47) so it never collides with the tests (e2e:
// 17100+, 127.0.0.30-37), and reads it like its users do:
//  - a WebSocket client on the gateway (/ws?encoding=raw, what the viewer asks
//    for by default), the figure: trigger → browser;
//  - a native ZeroMQ client on the gateway's client PUB: the baseline printed
//    beside it from the same run (and Kinovis' published 150-200 ms);
//  - a ZeroMQ subscriber on the capture PUB (SilhouetteFrames) and the fake
//    cameras' trigger log, for the stages before the MeshFrame exists.
//
// The trigger instant is exact, not inferred: the bench runs the capture
// daemon with `frame_id_origin: wall`, where room frame n is triggered at wall
// time n / frame_rate (capture/capture_daemon.cc TickClock), so trigger =
// frame_id * period. (MeshFrame.times.trigger_wall_ns is the earliest host
// receive time of the views, which leaves out trigger → exposure → transfer;
// it is printed too, as "first receive → browser", the e2e test's figure.)
//
// Stages (ms, p50 / p99 / mean over the measured frames; per view where marked):
//   trigger → exposure        fake camera fill callback (trigger log), per view
//   exposure → host receive   GVSP transfer + Aravis stream thread, per view
//   receive → view published  background subtraction, contours, JPEG, per view
//   trigger → capture         the last view of the frame published
//   capture → assembled, assembled → recon start, recon (EPVH), recon end →
//   published (sequencer), published → gateway, gateway encode + fan-out,
//   gateway → browser, published → native client.
// Also: bytes per mesh frame raw vs Draco (the gateway's encoders on the frames
// received), CPU per process of the room over the measured window, load average.
//
// Also the CPU of every thread of the room (by process and thread name), and
// the load average sampled every second of the window: wall latency on a
// shared 2-core machine is inflated when other engineers compile, so each
// figure is printed with the load it was measured under.
//
// --source replay: the recon → server → browser half alone. The bench itself
// plays the capture daemon: it renders the same simulated room beforehand
// (simulator RenderView, capture's SilhouetteExtractor on the mask, capture's
// JPEG encoder on the colour image, as capture_daemon.cc does) and publishes
// the 8 views of room frame n at wall time n × 40 ms on capture_pub, while
// `hullcast studio --without sim --without capture` runs the rest. Trigger =
// views published, so the figure is what recon, the gateway and the network
// add; the capture half (cameras, GVSP, background subtraction) is the
// difference to --source cameras (the default).
//
// Usage: latency_bench [--frames N] [--warmup N] [--width W --height H]
//                      [--without-track] [--port-base P] [--first-address A]
//                      [--timeout S] [--hullcast PATH] [--device aravis|hullcast]
//                      [--source cameras|replay] [--recon KEY=VALUE]... [--nice N]
//                      [--prerender FRAMES] [--serve KEY=VALUE]... (sim.serve keys)
#include <signal.h>
#include <time.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "core/clock.h"
#include "core/log.h"
#include "core/transport.h"
#include "proto/convert.h"
#include "proto/messages.h"
#include "server/monitor.h"
#include "server/ws_frame.h"
#include "tests/bench/latency/replay_views.h"
#include "tests/e2e/e2e_room.h"

using namespace hullcast;
namespace fs = std::filesystem;

namespace {

// Scene frames of empty stage the room opens on; the capture daemon learns
// each camera's background from the first 20 frames that camera delivers.
// 50 (2 s) was too short: in one --prerender 600 run three cameras finished
// learning 3.2 s into the serve, i.e. from frames after the empty stage, and
// 248 of 252 mesh frames came out empty (a view whose background holds the
// actors sees no one, and an empty view carves its frustum). 125 = 5 s.
constexpr int kEmptyFrames = 125;

struct Args {
  int frames = 300;   // measured mesh frames (after the warm-up)
  // First mesh frames not measured: start-up transients and the empty stage
  // (kEmptyFrames below; the first frames reach the client about 25 frames
  // after the serve starts, so the window opens ~25 frames into the scene).
  int warmup = 125;
  int width = 320, height = 240;
  bool track = true;
  int port_base = 18100;
  int first_address = 40;  // 127.0.0.<first_address + i>
  double timeout_s = 180;
  std::string hullcast;  // executable; default: this build's app/hullcast
  std::string device = "hullcast";  // sim.serve.device, the studio's default (ServeOptions::device); or aravis
  // Scene frames the simulated cameras render before the room starts
  // (sim.serve.prerender_frames): the room measured without the renderer's
  // CPU, which real cameras do not put on the host. 0: rendered live.
  int prerender = 0;
  std::string source = "cameras";  // cameras (the whole room) | replay (the bench publishes the views)
  std::vector<std::string> recon;  // extra recon: keys, "key=value"
  std::vector<std::string> serve;  // extra sim.serve: keys, "key=value" (e.g. prefetch_nice=5)
  int replay_distinct = 100;       // distinct rendered frames the replay cycles through
  // Nice value of the bench and so of the room it starts (children inherit
  // it). Negative (root) approximates a dedicated machine on this shared one:
  // the room gets the cores before the other engineers' compilers do. 0 = as is.
  int nice = 0;
};

bool ParseArgs(int argc, char** argv, Args* a) {
  for (int i = 1; i < argc; ++i) {
    const std::string k = argv[i];
    auto next = [&](auto* out) {
      if (i + 1 >= argc) return false;
      std::istringstream in(argv[++i]);
      in >> *out;
      return !in.fail();
    };
    bool ok = true;
    if (k == "--frames") ok = next(&a->frames);
    else if (k == "--warmup") ok = next(&a->warmup);
    else if (k == "--width") ok = next(&a->width);
    else if (k == "--height") ok = next(&a->height);
    else if (k == "--port-base") ok = next(&a->port_base);
    else if (k == "--first-address") ok = next(&a->first_address);
    else if (k == "--timeout") ok = next(&a->timeout_s);
    else if (k == "--hullcast") ok = next(&a->hullcast);
    else if (k == "--device") ok = next(&a->device);
    else if (k == "--nice") ok = next(&a->nice);
    else if (k == "--prerender") ok = next(&a->prerender) && a->prerender >= 0;
    else if (k == "--source") ok = next(&a->source) && (a->source == "cameras" || a->source == "replay");
    else if (k == "--recon") {
      std::string kv;
      ok = next(&kv) && kv.find('=') != std::string::npos;
      if (ok) a->recon.push_back(kv);
    }
    else if (k == "--serve") {
      std::string kv;
      ok = next(&kv) && kv.find('=') != std::string::npos;
      if (ok) a->serve.push_back(kv);
    }
    else if (k == "--without-track") a->track = false;
    else ok = false;
    if (!ok) {
      std::fprintf(stderr, "latency_bench: bad argument '%s'\n", k.c_str());
      return false;
    }
  }
  return a->frames > 0 && a->warmup >= 0;
}

constexpr int64_t kPeriodNs = 40'000'000;  // 25 fps

std::string RoomYaml(const Args& a, const fs::path& dir) {
  std::ostringstream y;
  y << "room: latency-bench\nframe_rate: 25\nendpoints:\n";
  const char* names[] = {"capture_pub", "assembler_push", "sequencer_pull", "mesh_pub", "track_pub",
                         "health_pub", "client_pub", "control"};
  for (int i = 0; i < 8; ++i) y << "  " << names[i] << ": tcp://127.0.0.1:" << a.port_base + i << "\n";
  y << "  http: http://127.0.0.1:" << a.port_base + 8 << "\n";
  y << "security: {control_token: latency-bench}\nhosts:\n  - {name: local, address: 127.0.0.1}\ncameras:\n";
  for (int i = 0; i < 8; ++i) {
    char id[16], serial[16];
    std::snprintf(id, sizeof(id), "cam%02d", i);
    std::snprintf(serial, sizeof(serial), "HC-LAT-%02d", i);
    y << "  - {id: " << id << ", backend: aravis, host: local, address: 127.0.0." << a.first_address + i
      << ", serial: " << serial << "}\n";
  }
  y << "sim: {motion: handshake, seed: 7, num_cameras: 8, layout: ring, width: " << a.width << ", height: " << a.height
    << ", frame_rate: 25, empty_frames: " << kEmptyFrames << ", serve: {device: " << a.device
    << ", prerender_frames: " << a.prerender;
  for (const std::string& kv : a.serve) {
    const size_t eq = kv.find('=');
    y << ", " << kv.substr(0, eq) << ": " << kv.substr(eq + 1);
  }
  y << ", trigger_log: '" << (dir / "triggers.jsonl").string() << "'}}\n";
  // frame_id_origin wall: room frame n is triggered at wall time n * 40 ms.
  y << "capture: {learn_frames: 20, frame_id_origin: wall, background_dir: '" << (dir / "backgrounds").string()
    << "', background: {mode: combined}}\n";
  if (!a.recon.empty()) {
    y << "recon: {";
    for (size_t i = 0; i < a.recon.size(); ++i) {
      const size_t eq = a.recon[i].find('=');
      y << (i ? ", " : "") << a.recon[i].substr(0, eq) << ": " << a.recon[i].substr(eq + 1);
    }
    y << "}\n";
  }
  return y.str();
}

// The studio runs as its own process tree, started like the e2e tests start it.
using e2e::Spawn;

// --- what the clients saw ----------------------------------------------------------

struct NativeRec {
  int64_t recv_wall = 0;
  v1::StageTimes times;
  double recon_ms = 0;
  bool partial = false;
  bool empty = false;  // no faces: the empty stage (cameras mode's first frames), not measured
  size_t bytes = 0;
  std::optional<uint64_t> previous;  // MeshFrame.previous_frame_id (gap notice)
};
struct WsRec {
  int64_t recv_wall = 0;
  server::WsStamps stamps{};
  size_t bytes = 0;
};
struct ViewRec {
  int camera = 0;
  int64_t receive_wall = 0, publish_wall = 0;
  int64_t exposure_camera = 0;  // the camera's timestamp of the frame (matches the trigger log)
};

struct Observed {
  std::mutex mu;
  std::map<uint64_t, NativeRec> native;
  std::map<uint64_t, WsRec> ws;
  std::map<uint64_t, std::vector<ViewRec>> views;
  std::vector<std::string> sample_frames;  // serialized MeshFrames, for raw vs Draco bytes
  uint64_t first_native = 0;
};

// Subscribes to the capture PUB and the gateway's client PUB until `stop`.
void ZmqLoop(const Args& a, Observed* obs, const std::atomic<bool>* stop) {
  transport::SocketOptions so;
  so.recv_hwm = 10000;
  so.subscriptions = {"mesh"};
  auto native = transport::Connect(zmq::socket_type::sub, "tcp://127.0.0.1:" + std::to_string(a.port_base + 6), so);
  so.subscriptions = {""};
  auto capture = transport::Connect(zmq::socket_type::sub, "tcp://127.0.0.1:" + std::to_string(a.port_base + 0), so);
  if (!native.ok() || !capture.ok()) {
    std::fprintf(stderr, "latency_bench: cannot connect the ZeroMQ clients\n");
    return;
  }
  zmq::pollitem_t items[] = {{native.value().handle(), 0, ZMQ_POLLIN, 0}, {capture.value().handle(), 0, ZMQ_POLLIN, 0}};
  while (!stop->load()) {
    try {
      zmq::poll(items, 2, std::chrono::milliseconds(50));
    } catch (const zmq::error_t&) {
      continue;
    }
    for (;;) {
      auto r = transport::TryReceive(native.value());
      if (!r.ok() || !r.value().has_value()) break;
      const int64_t now = WallNanos();
      auto frame = proto::ParseMessage<v1::MeshFrame>(r.value()->bytes());
      if (!frame.ok()) continue;
      std::lock_guard lock(obs->mu);
      NativeRec& n = obs->native[frame.value().frame_id()];
      n.recv_wall = now;
      n.times = frame.value().times();
      n.recon_ms = frame.value().stats().recon_ms();
      n.partial = frame.value().stats().partial();
      n.empty = frame.value().faces_size() == 0 && frame.value().draco().empty();
      n.bytes = r.value()->bytes().size();
      if (frame.value().has_previous_frame_id()) n.previous = frame.value().previous_frame_id();
      if (obs->first_native == 0) obs->first_native = frame.value().frame_id();
      if (obs->sample_frames.size() < 100 && obs->native.size() > static_cast<size_t>(a.warmup)) {
        obs->sample_frames.emplace_back(r.value()->bytes());
      }
    }
    for (;;) {
      auto r = transport::TryReceive(capture.value());
      if (!r.ok() || !r.value().has_value()) break;
      if (r.value()->topic == "health") continue;
      auto view = proto::ParseMessage<v1::SilhouetteFrame>(r.value()->bytes());
      if (!view.ok()) continue;
      std::lock_guard lock(obs->mu);
      obs->views[view.value().frame_id()].push_back(
          {static_cast<int>(view.value().camera_index()), view.value().receive_wall_ns(), view.value().publish_wall_ns(),
           view.value().exposure_camera_ns()});
    }
  }
}

// A browser-like WebSocket client: blocking reads on its own thread until the
// connection closes (the bench shuts the socket down to stop it).
class WsClient {
 public:
  ~WsClient() { Stop(); }
  bool Connect(int port, const std::string& encoding, Observed* obs) {
    namespace net = boost::asio;
    using tcp = net::ip::tcp;
    try {
      ws_ = std::make_unique<boost::beast::websocket::stream<tcp::socket>>(ioc_);
      ws_->next_layer().connect(tcp::endpoint(net::ip::make_address("127.0.0.1"), static_cast<uint16_t>(port)));
      ws_->next_layer().set_option(tcp::no_delay(true));
      ws_->read_message_max(256 << 20);
      ws_->handshake("127.0.0.1:" + std::to_string(port), "/ws?encoding=" + encoding);
    } catch (const boost::system::system_error&) {
      ws_.reset();
      return false;
    }
    thread_ = std::thread([this, obs] { Loop(obs); });
    return true;
  }
  void Stop() {
    if (ws_ && thread_.joinable()) {
      ::shutdown(ws_->next_layer().native_handle(), SHUT_RDWR);  // unblocks the read
      thread_.join();
    }
  }

 private:
  void Loop(Observed* obs) {
    boost::beast::flat_buffer buffer;
    for (;;) {
      boost::beast::error_code ec;
      ws_->read(buffer, ec);
      const int64_t now = WallNanos();
      if (ec) return;
      const auto data = buffer.cdata();
      const std::string_view bytes(static_cast<const char*>(data.data()), data.size());
      if (ws_->got_binary() && bytes.substr(0, 4) == "HCMF") {
        auto h = server::DecodeWsMeshHeader(bytes);
        if (h.ok()) {
          std::lock_guard lock(obs->mu);
          obs->ws[h.value().frame_id] = {now, h.value().stamps, bytes.size()};
        }
      }
      buffer.consume(buffer.size());
    }
  }
  boost::asio::io_context ioc_;
  std::unique_ptr<boost::beast::websocket::stream<boost::asio::ip::tcp::socket>> ws_;
  std::thread thread_;
};

// --- replay: the bench as the capture daemon ----------------------------------------

// Publishes room frame n's views at wall time n × period on `pub` until `stop`.
// A tick the bench itself could not make within a period is skipped (counted):
// it would otherwise be measured as recon latency.
void ReplayLoop(const std::vector<std::vector<v1::SilhouetteFrame>>& frames, zmq::socket_t* pub,
                const std::atomic<bool>* stop, std::atomic<uint64_t>* published, std::atomic<uint64_t>* skipped) {
  for (uint64_t n = static_cast<uint64_t>(WallNanos() / kPeriodNs) + 1; !stop->load(); ++n) {
    const int64_t at = static_cast<int64_t>(n) * kPeriodNs;
    const timespec ts{static_cast<time_t>(at / 1'000'000'000), static_cast<long>(at % 1'000'000'000)};
    while (clock_nanosleep(CLOCK_REALTIME, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    }
    if (WallNanos() - at > kPeriodNs) {
      const uint64_t now_n = static_cast<uint64_t>(WallNanos() / kPeriodNs);
      skipped->fetch_add(now_n - n);
      n = now_n;
      continue;
    }
    for (const auto& view : frames[n % frames.size()]) {
      v1::SilhouetteFrame v = view;
      v.set_frame_id(n);
      v.set_receive_wall_ns(at);  // "trigger": the bench stands in for camera and capture
      v.set_publish_wall_ns(WallNanos());
      (void)transport::Send(*pub, v.camera_id(), v);
    }
    published->fetch_add(1);
  }
}

// --- CPU of the room's processes and threads -----------------------------------------

struct ProcCpu {
  std::string name;
  double seconds = 0;
  std::map<int, std::pair<std::string, double>> threads;  // tid → (thread name, seconds)
};

std::string ReadText(const fs::path& p) {
  std::ifstream in(p);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// comm, ppid and utime + stime from a /proc stat line; false when unreadable.
bool ParseStat(const std::string& text, std::string* comm, long* ppid, double* seconds) {
  const size_t open = text.find('('), close = text.rfind(')');
  if (open == std::string::npos || close == std::string::npos || close < open) return false;
  *comm = text.substr(open + 1, close - open - 1);
  std::istringstream in(text.substr(close + 2));
  std::vector<std::string> f;
  for (std::string t; in >> t;) f.push_back(t);
  if (f.size() < 13) return false;
  static const double tick = static_cast<double>(sysconf(_SC_CLK_TCK));
  *ppid = std::stol(f[1]);
  *seconds = (std::stod(f[11]) + std::stod(f[12])) / tick;
  return true;
}

// utime + stime of every child of `parent` and of each of its threads, by
// subcommand name (argv[1], with the recon role).
std::map<int, ProcCpu> ChildrenCpu(pid_t parent) {
  std::map<int, ProcCpu> out;
  std::error_code ec;
  // Processes come and go while /proc is listed: never throw from here.
  for (fs::directory_iterator it("/proc", ec), end; !ec && it != end; it.increment(ec)) try {
    const auto& e = *it;
    const std::string pid = e.path().filename().string();
    if (pid.empty() || !std::all_of(pid.begin(), pid.end(), ::isdigit)) continue;
    std::string comm;
    long ppid = 0;
    double seconds = 0;
    if (!ParseStat(ReadText(e.path() / "stat"), &comm, &ppid, &seconds) || ppid != parent) continue;
    const std::string cmdline = ReadText(e.path() / "cmdline");
    std::vector<std::string> argv;
    for (size_t p = 0; p < cmdline.size();) {
      const size_t z = cmdline.find('\0', p);
      argv.push_back(cmdline.substr(p, z - p));
      p = z == std::string::npos ? cmdline.size() : z + 1;
    }
    ProcCpu proc{argv.size() > 1 ? argv[1] : "?", seconds, {}};
    for (size_t i = 2; i + 1 < argv.size(); ++i) {
      if (argv[i] == "--role") proc.name += "-" + argv[i + 1];
    }
    std::error_code tec;
    for (fs::directory_iterator t(e.path() / "task", tec), tend; !tec && t != tend; t.increment(tec)) {
      std::string tcomm;
      long tppid = 0;
      double tsec = 0;
      if (ParseStat(ReadText(t->path() / "stat"), &tcomm, &tppid, &tsec)) {
        proc.threads[std::stoi(t->path().filename().string())] = {tcomm, tsec};
      }
    }
    out[std::stoi(pid)] = std::move(proc);
  } catch (const std::exception&) {
  }
  return out;
}

double SelfCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + ts.tv_nsec * 1e-9;
}

std::string LoadAverage() {
  std::ifstream in("/proc/loadavg");
  std::string a, b, c;
  in >> a >> b >> c;
  return a + " " + b + " " + c;
}

// --- statistics --------------------------------------------------------------------

struct Row {
  explicit Row(std::string n) : name(std::move(n)) {}
  std::string name;
  std::vector<double> ms;
};

void PrintRow(const Row& r) {
  if (r.ms.empty()) {
    std::printf("  %-44s %8s\n", r.name.c_str(), "n/a");
    return;
  }
  double sum = 0;
  for (double v : r.ms) sum += v;
  std::printf("  %-44s p50 %7.2f  p99 %7.2f  mean %7.2f  max %7.2f ms  (n %zu)\n", r.name.c_str(),
              server::Percentile(r.ms, 0.5), server::Percentile(r.ms, 0.99), sum / r.ms.size(),
              *std::max_element(r.ms.begin(), r.ms.end()), r.ms.size());
}

double Ms(int64_t later, int64_t earlier) { return (later - earlier) * 1e-6; }

}  // namespace

int main(int argc, char** argv) {
  Args a;
  if (!ParseArgs(argc, argv, &a)) return 2;
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // lines reach a pipe as they are printed
  SetLogLevels("warn");
  const fs::path dir = fs::path(HULLCAST_BINARY_DIR) / "latency-bench";
  fs::create_directories(dir);
  const std::string config = (dir / "room.yaml").string();
  std::ofstream(config) << RoomYaml(a, dir);
  const std::string log = (dir / "studio.log").string();
  const bool replay = a.source == "replay";
  if (a.nice != 0 && setpriority(PRIO_PROCESS, 0, a.nice) != 0) {
    std::fprintf(stderr, "latency_bench: setpriority(%d): %s\n", a.nice, std::strerror(errno));
    return 1;
  }
  std::printf("latency bench: 8 cameras %dx%d at 25 fps, %d measured mesh frames after %d warm-up; track %s; "
              "source %s%s%s\n",
              a.width, a.height, a.frames, a.warmup, a.track ? "on" : "off",
              replay ? "replay (the bench publishes the views; no sim, no capture)" : "cameras, GigE Vision device ",
              replay ? "" : a.device.c_str(),
              replay ? ""
              : a.prerender > 0 ? (", views of the first " + std::to_string(a.prerender) +
                                   " scene frames pre-rendered (the renderer off the host while measured)").c_str()
                                : ", views rendered live on this host");
  std::printf("  config %s, studio log %s\n  load average before: %s; nice %d%s\n", config.c_str(), log.c_str(),
              LoadAverage().c_str(), a.nice, a.nice < 0 ? " (room ahead of the other engineers' jobs)" : "");
  std::fflush(stdout);

  Observed obs;
  std::atomic<bool> stop{false};
  std::vector<std::vector<v1::SilhouetteFrame>> replay_frames;
  std::optional<zmq::socket_t> replay_pub;
  std::atomic<uint64_t> replay_published{0}, replay_skipped{0};
  if (replay) {
    Stopwatch sw;
    auto frames = bench::RenderReplay(config, a.replay_distinct);
    if (!frames.ok()) {
      std::fprintf(stderr, "latency_bench: %s\n", frames.status().ToString().c_str());
      return 1;
    }
    replay_frames = std::move(frames->frames);
    size_t bytes = 0;
    for (const auto& f : replay_frames)
      for (const auto& v : f) bytes += v.ByteSizeLong();
    std::printf("  replay: %zu distinct frames rendered in %.1f s, %.0f bytes per view (contours + JPEG)\n",
                replay_frames.size(), sw.ElapsedMs() * 1e-3, double(bytes) / (8.0 * replay_frames.size()));
    auto pub = transport::Bind(zmq::socket_type::pub, "tcp://127.0.0.1:" + std::to_string(a.port_base + 0));
    if (!pub.ok()) {
      std::fprintf(stderr, "latency_bench: capture_pub: %s\n", pub.status().ToString().c_str());
      return 1;
    }
    replay_pub = std::move(pub).value();
  }
  std::thread zmq_thread([&] { ZmqLoop(a, &obs, &stop); });
  std::thread replay_thread;
  if (replay) {
    replay_thread = std::thread([&] { ReplayLoop(replay_frames, &*replay_pub, &stop, &replay_published, &replay_skipped); });
  }

  const std::string exe = a.hullcast.empty() ? std::string(HULLCAST_BINARY_DIR) + "/app/hullcast" : a.hullcast;
  std::vector<std::string> args = {exe, "studio", "--config", config, "--timeout", std::to_string(int(a.timeout_s))};
  std::vector<std::string> without;
  if (!a.track) without.push_back("track");
  if (replay) without.insert(without.end(), {"sim", "capture"});
  for (const auto& w : without) args.insert(args.end(), {"--without", w});
  const pid_t studio = Spawn(args, log);
  if (studio <= 0) return 1;

  // Browser: connect once the gateway accepts WebSocket upgrades.
  WsClient ws;
  const Deadline connect_deadline(std::chrono::seconds(60));
  bool connected = false;
  while (!connected && !connect_deadline.Expired()) {
    connected = ws.Connect(a.port_base + 8, "raw", &obs);
    if (!connected) std::this_thread::sleep_for(std::chrono::milliseconds(100));  // retry interval inside the deadline
  }
  if (!connected) std::fprintf(stderr, "latency_bench: no WebSocket connection to the gateway\n");

  // Measure from the (warmup+1)-th frame the native client saw.
  const Deadline deadline(std::chrono::milliseconds(static_cast<int64_t>(a.timeout_s * 1000)));
  std::map<int, ProcCpu> cpu0;
  double self0 = 0;
  int64_t window0 = 0, last_load_sample = 0;
  std::vector<double> load_samples;  // 1-min load average, every second of the window
  bool exited = false;
  int status = 0;
  while (!deadline.Expired()) {
    size_t n = 0;
    {
      std::lock_guard lock(obs.mu);
      n = obs.native.size();
    }
    if (window0 == 0 && n >= static_cast<size_t>(a.warmup)) {
      cpu0 = ChildrenCpu(studio);
      self0 = SelfCpuSeconds();
      window0 = MonotonicNanos();
    }
    if (window0 > 0 && MonotonicNanos() - last_load_sample >= 1'000'000'000) {
      last_load_sample = MonotonicNanos();
      load_samples.push_back(std::stod(LoadAverage()));
    }
    if (n >= static_cast<size_t>(a.warmup + a.frames)) break;
    if (waitpid(studio, &status, WNOHANG) == studio) {
      exited = true;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));  // progress polling interval inside the deadline
  }
  const std::map<int, ProcCpu> cpu1 = ChildrenCpu(studio);
  const double self1 = SelfCpuSeconds();
  const double window_s = window0 > 0 ? (MonotonicNanos() - window0) * 1e-9 : 0;
  const std::string load_after = LoadAverage();
  if (!exited) {
    kill(studio, SIGINT);
    const Deadline quit(std::chrono::seconds(20));
    while (!quit.Expired() && waitpid(studio, &status, WNOHANG) != studio) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));  // shutdown polling interval inside the deadline
    }
    if (quit.Expired()) {
      kill(studio, SIGKILL);
      waitpid(studio, &status, 0);
    }
  } else {
    std::fprintf(stderr, "latency_bench: studio exited early (status %d); see %s\n", status, log.c_str());
  }
  ws.Stop();
  stop = true;
  zmq_thread.join();
  if (replay_thread.joinable()) replay_thread.join();

  // --- the breakdown ---------------------------------------------------------------
  std::lock_guard lock(obs.mu);
  std::vector<uint64_t> ids;
  for (const auto& [id, n] : obs.native) ids.push_back(id);
  if (ids.size() <= static_cast<size_t>(a.warmup)) {
    std::printf("latency_bench: only %zu mesh frames received; see %s\n", ids.size(), log.c_str());
    return 1;
  }
  const uint64_t first = ids[a.warmup], last = ids.back();

  // Fake camera fills (trigger log), matched to the views exactly by camera
  // and camera timestamp (SilhouetteFrame.exposure_camera_ns is the buffer
  // timestamp the fake camera logged as timestamp_ns): a trigger the camera
  // executes late then shows as trigger → exposure, not as transfer time.
  // Views without a match (another device, log lines lost) are counted.
  std::map<std::pair<int, int64_t>, int64_t> fill;  // (camera, camera timestamp) → fill wall
  {
    std::ifstream in(dir / "triggers.jsonl");
    for (std::string line; std::getline(in, line);) {
      int camera = -1;
      long long wall = 0, stamp = 0;
      const size_t c = line.find("\"camera\":"), w = line.find("\"wall_ns\":"), t = line.find("\"timestamp_ns\":");
      if (c == std::string::npos || w == std::string::npos || t == std::string::npos) continue;
      if (std::sscanf(line.c_str() + c + 9, "%d", &camera) != 1 || std::sscanf(line.c_str() + w + 10, "%lld", &wall) != 1 ||
          std::sscanf(line.c_str() + t + 15, "%lld", &stamp) != 1)
        continue;
      fill[{camera, stamp}] = wall;
    }
  }
  size_t views_unmatched = 0;

  Row trig_fill{"trigger -> exposure (fake camera fill) [view]"}, fill_recv{"exposure -> host receive (GVSP) [view]"},
      recv_pub{"receive -> view published (silhouette) [view]"}, trig_first{"trigger -> first view received"},
      trig_cap{"trigger -> capture (last view published)"}, cap_asm{"capture -> assembled"},
      asm_rs{"assembled -> recon start (free worker)"}, recon{"recon start -> end (worker)"},
      r_epvh{"  of which EPVH (prepare .. topology)"}, r_colour{"  of which colour (JPEG decode, visibility)"},
      r_encode{"  of which geometry out (raw arrays / Draco)"}, re_pub{"recon end -> published (sequencer)"},
      pub_gw{"published -> gateway received"}, gw{"gateway received -> sent (encode, fan-out)"},
      gw_br{"gateway sent -> browser receive"}, pub_native{"published -> native client receive"},
      t_browser{"TRIGGER -> BROWSER (WebSocket raw)"}, t_native{"trigger -> native client (ZeroMQ), baseline"},
      first_browser{"first view received -> browser (e2e figure)"};
  size_t measured = 0, ws_measured = 0, partial = 0, empty = 0;
  for (uint64_t id : ids) {
    if (id < first) continue;
    const NativeRec& n = obs.native[id];
    if (n.empty) {
      ++empty;
      continue;
    }
    const int64_t T = static_cast<int64_t>(id) * kPeriodNs;
    const auto& t = n.times;
    ++measured;
    partial += n.partial ? 1 : 0;
    if (auto v = obs.views.find(id); v != obs.views.end()) {
      for (const ViewRec& r : v->second) {
        if (auto f = fill.find({r.camera, r.exposure_camera}); f != fill.end()) {
          trig_fill.ms.push_back(Ms(f->second, T));
          fill_recv.ms.push_back(Ms(r.receive_wall, f->second));
        } else if (!replay) {
          ++views_unmatched;
        }
        recv_pub.ms.push_back(Ms(r.publish_wall, r.receive_wall));
      }
    }
    if (t.trigger_wall_ns() > 0) trig_first.ms.push_back(Ms(t.trigger_wall_ns(), T));
    trig_cap.ms.push_back(Ms(t.capture_wall_ns(), T));
    cap_asm.ms.push_back(Ms(t.assembled_wall_ns(), t.capture_wall_ns()));
    asm_rs.ms.push_back(Ms(t.recon_start_wall_ns(), t.assembled_wall_ns()));
    recon.ms.push_back(Ms(t.recon_end_wall_ns(), t.recon_start_wall_ns()));
    {
      // Sub-stages from the worker's stage stamps (recon/worker.cc): ends of
      // the EPVH stages, then colour, then the geometry going into the message.
      int64_t epvh_end = 0, colour_end = 0;
      for (const auto& e : t.extra()) {
        if (e.stage() == "epvh_topology") epvh_end = e.wall_ns();
        if (e.stage() == "colour") colour_end = e.wall_ns();
      }
      if (epvh_end > 0) {
        r_epvh.ms.push_back(Ms(epvh_end, t.recon_start_wall_ns()));
        const int64_t finished = colour_end > 0 ? colour_end : epvh_end;
        if (colour_end > 0) r_colour.ms.push_back(Ms(colour_end, epvh_end));
        r_encode.ms.push_back(Ms(t.recon_end_wall_ns(), finished));
      }
    }
    re_pub.ms.push_back(Ms(t.published_wall_ns(), t.recon_end_wall_ns()));
    pub_native.ms.push_back(Ms(n.recv_wall, t.published_wall_ns()));
    t_native.ms.push_back(Ms(n.recv_wall, T));
    if (auto w = obs.ws.find(id); w != obs.ws.end()) {
      ++ws_measured;
      const auto& s = w->second.stamps;
      pub_gw.ms.push_back(Ms(s[int(server::WsStamp::kGatewayReceived)], s[int(server::WsStamp::kPublished)]));
      gw.ms.push_back(Ms(s[int(server::WsStamp::kGatewaySent)], s[int(server::WsStamp::kGatewayReceived)]));
      gw_br.ms.push_back(Ms(w->second.recv_wall, s[int(server::WsStamp::kGatewaySent)]));
      t_browser.ms.push_back(Ms(w->second.recv_wall, T));
      if (t.trigger_wall_ns() > 0) first_browser.ms.push_back(Ms(w->second.recv_wall, t.trigger_wall_ns()));
    }
  }
  // Gap notices (MeshFrame.previous_frame_id): frames the room dropped, as
  // opposed to frames this client lost.
  uint64_t room_dropped = 0, notices = 0, unannounced = 0;
  for (size_t i = static_cast<size_t>(a.warmup) + 1; i < ids.size(); ++i) {
    const NativeRec& n = obs.native[ids[i]];
    const uint64_t skipped = ids[i] - ids[i - 1] - 1;
    if (n.previous && ids[i] > *n.previous + 1) {
      ++notices;
      room_dropped += ids[i] - *n.previous - 1;
    }
    const uint64_t announced = n.previous && *n.previous >= ids[i - 1] ? ids[i] - *n.previous - 1 : 0;
    if (skipped > announced) unannounced += skipped - announced;
  }
  const uint64_t span = last - first + 1;
  std::printf("\nframes %" PRIu64 "..%" PRIu64 " (%" PRIu64 " triggers): native client received %zu (%.1f %%), "
              "browser %zu (%.1f %%), partial %zu; %zu empty-stage frames not measured\n",
              first, last, span, measured, 100.0 * measured / span, ws_measured, 100.0 * ws_measured / span, partial,
              empty);
  std::printf("gap notices (MeshFrame.previous_frame_id): %" PRIu64 " frames dropped by the room in %" PRIu64
              " gaps; %" PRIu64 " frames lost between the gateway and the native client\n",
              room_dropped, notices, unannounced);
  std::printf("per-stage latency (wall clock; trigger = frame id x 40 ms, capture frame_id_origin wall; %zu views "
              "without a trigger-log match):\n",
              views_unmatched);
  for (const Row* r : {&trig_fill, &fill_recv, &recv_pub, &trig_first, &trig_cap, &cap_asm, &asm_rs, &recon, &r_epvh,
                       &r_colour, &r_encode, &re_pub,
                       &pub_gw, &gw, &gw_br, &pub_native}) {
    PrintRow(*r);
  }
  std::printf("end to end:\n");
  PrintRow(t_browser);
  PrintRow(t_native);
  PrintRow(first_browser);
  const double p99 = t_browser.ms.empty() ? NAN : server::Percentile(t_browser.ms, 0.99);
  const double p99_native = t_native.ms.empty() ? NAN : server::Percentile(t_native.ms, 0.99);
  double load_min = NAN, load_max = NAN, load_mean = NAN;
  if (!load_samples.empty()) {
    load_min = *std::min_element(load_samples.begin(), load_samples.end());
    load_max = *std::max_element(load_samples.begin(), load_samples.end());
    double sum = 0;
    for (double l : load_samples) sum += l;
    load_mean = sum / load_samples.size();
  }
  std::printf("  figure%s: trigger-to-browser p50 %.1f ms, p99 %.1f ms (target p99 <= 60 ms: %s) at load %.2f "
              "(1-min average over the window: min %.2f, max %.2f, 2 cores); native baseline p99 %.1f ms "
              "(browser/native %.2fx); Kinovis (published) 150-200 ms: p99 is %.2fx of 150 ms\n",
              replay ? " (replay: views published -> browser, the recon + server half)" : "",
              t_browser.ms.empty() ? NAN : server::Percentile(t_browser.ms, 0.5), p99, p99 <= 60 ? "met" : "NOT met",
              load_mean, load_min, load_max, p99_native, p99 / p99_native, p99 / 150.0);
  if (replay) {
    std::printf("  replay: %" PRIu64 " frames published, %" PRIu64 " ticks skipped by the bench itself\n",
                replay_published.load(), replay_skipped.load());
  }

  // Bytes per mesh frame: the gateway's encoders on the frames received.
  double raw_bytes = 0, draco_bytes = 0, proto_bytes = 0, draco_ms = 0;
  size_t coded = 0;
  for (const auto& bytes : obs.sample_frames) {
    auto f = proto::ParseMessage<v1::MeshFrame>(bytes);
    if (!f.ok()) continue;
    const server::WsStamps stamps = server::StampsFromTimes(f.value().times());
    auto raw = server::EncodeWsMesh(f.value(), stamps);
    Stopwatch sw;
    auto draco = server::EncodeWsMeshDraco(f.value(), stamps);
    const double ms = sw.ElapsedMs();
    if (!raw.ok() || !draco.ok()) continue;
    raw_bytes += raw.value().size();
    draco_bytes += draco.value().size();
    proto_bytes += bytes.size();
    draco_ms += ms;
    ++coded;
  }
  if (coded > 0) {
    std::printf("bytes per mesh frame (%zu frames): WebSocket raw %.0f, Draco %.0f (raw/Draco %.2fx, Draco encode "
                "%.2f ms), protobuf MeshFrame %.0f\n",
                coded, raw_bytes / coded, draco_bytes / coded, raw_bytes / draco_bytes, draco_ms / coded,
                proto_bytes / coded);
  }
  if (window_s > 0) {
    std::printf("CPU over the %.1f s window (%% of one core; threads >= 1%%, same-named threads summed):\n", window_s);
    double total = 0;
    for (const auto& [pid, p] : cpu1) {
      const ProcCpu* before = cpu0.count(pid) ? &cpu0.at(pid) : nullptr;
      const double pct = 100.0 * (p.seconds - (before ? before->seconds : 0)) / window_s;
      total += pct;
      std::map<std::string, std::pair<double, int>> by_name;  // thread name → (%, count)
      for (const auto& [tid, t] : p.threads) {
        double t0 = 0;
        if (before) {
          if (auto b = before->threads.find(tid); b != before->threads.end()) t0 = b->second.second;
        }
        auto& slot = by_name[t.first];
        slot.first += 100.0 * (t.second - t0) / window_s;
        ++slot.second;
      }
      std::vector<std::pair<double, std::string>> top;
      for (const auto& [name, v] : by_name) {
        if (v.first >= 1.0) top.push_back({v.first, name + (v.second > 1 ? " x" + std::to_string(v.second) : "")});
      }
      std::sort(top.rbegin(), top.rend());
      std::printf("  %-18s %4.0f%% (pid %d):", p.name.c_str(), pct, pid);
      for (const auto& [v, name] : top) std::printf(" %s %.0f%%", name.c_str(), v);
      std::printf("\n");
    }
    std::printf("  room total %.0f%%, bench %.0f%%\n", total, 100.0 * (self1 - self0) / window_s);
  }
  std::printf("load average after: %s (2 cores shared with the other engineers)\n", load_after.c_str());
  return 0;
}
