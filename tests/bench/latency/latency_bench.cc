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
// Usage: latency_bench [--frames N] [--warmup N] [--width W --height H]
//                      [--without-track] [--port-base P] [--first-address A]
//                      [--timeout S] [--hullcast PATH] [--device aravis|hullcast]
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>

#include <algorithm>
#include <atomic>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "core/clock.h"
#include "core/log.h"
#include "core/transport.h"
#include "proto/messages.h"
#include "server/monitor.h"
#include "server/ws_frame.h"
#include "tests/e2e/e2e_room.h"

using namespace hullcast;
namespace fs = std::filesystem;

namespace {

struct Args {
  int frames = 300;   // measured mesh frames (after the warm-up)
  int warmup = 25;    // first mesh frames not measured (start-up transients)
  int width = 320, height = 240;
  bool track = true;
  int port_base = 18100;
  int first_address = 40;  // 127.0.0.<first_address + i>
  double timeout_s = 180;
  std::string hullcast;  // executable; default: this build's app/hullcast
  std::string device = "aravis";  // sim.serve.device: aravis | hullcast (simulator/gv_device.h)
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
    << ", frame_rate: 25, empty_frames: 50, serve: {device: " << a.device << ", trigger_log: '"
    << (dir / "triggers.jsonl").string() << "'}}\n";
  // frame_id_origin wall: room frame n is triggered at wall time n * 40 ms.
  y << "capture: {learn_frames: 20, frame_id_origin: wall, background_dir: '" << (dir / "backgrounds").string()
    << "', background: {mode: combined}}\n";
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
  size_t bytes = 0;
};
struct WsRec {
  int64_t recv_wall = 0;
  server::WsStamps stamps{};
  size_t bytes = 0;
};
struct ViewRec {
  int camera = 0;
  int64_t receive_wall = 0, publish_wall = 0;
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
      n.bytes = r.value()->bytes().size();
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
          {static_cast<int>(view.value().camera_index()), view.value().receive_wall_ns(), view.value().publish_wall_ns()});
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

// --- CPU of the room's processes ------------------------------------------------------

struct ProcCpu {
  std::string name;
  double seconds = 0;
};

// utime + stime of every child of `parent`, by subcommand name (argv[1]).
std::map<int, ProcCpu> ChildrenCpu(pid_t parent) {
  std::map<int, ProcCpu> out;
  const double tick = static_cast<double>(sysconf(_SC_CLK_TCK));
  std::error_code ec;
  // Processes come and go while /proc is listed: never throw from here.
  for (fs::directory_iterator it("/proc", ec), end; !ec && it != end; it.increment(ec)) try {
    const auto& e = *it;
    const std::string pid = e.path().filename().string();
    if (pid.empty() || !std::all_of(pid.begin(), pid.end(), ::isdigit)) continue;
    std::ifstream stat(e.path() / "stat");
    std::string text((std::istreambuf_iterator<char>(stat)), std::istreambuf_iterator<char>());
    const size_t close = text.rfind(')');
    if (close == std::string::npos) continue;
    std::istringstream in(text.substr(close + 2));
    std::vector<std::string> f;
    for (std::string t; in >> t;) f.push_back(t);
    if (f.size() < 13 || std::stol(f[1]) != parent) continue;
    std::ifstream cmd(e.path() / "cmdline");
    std::string cmdline((std::istreambuf_iterator<char>(cmd)), std::istreambuf_iterator<char>());
    std::vector<std::string> argv;
    for (size_t p = 0; p < cmdline.size();) {
      const size_t z = cmdline.find('\0', p);
      argv.push_back(cmdline.substr(p, z - p));
      p = z == std::string::npos ? cmdline.size() : z + 1;
    }
    out[std::stoi(pid)] = {argv.size() > 1 ? argv[1] : "?", (std::stod(f[11]) + std::stod(f[12])) / tick};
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
  std::printf("latency bench: 8 cameras %dx%d at 25 fps, %d measured mesh frames after %d warm-up; track %s; "
              "GigE Vision device %s\n",
              a.width, a.height, a.frames, a.warmup, a.track ? "on" : "off", a.device.c_str());
  std::printf("  config %s, studio log %s\n  load average before: %s\n", config.c_str(), log.c_str(),
              LoadAverage().c_str());
  std::fflush(stdout);

  Observed obs;
  std::atomic<bool> stop{false};
  std::thread zmq_thread([&] { ZmqLoop(a, &obs, &stop); });

  const std::string exe = a.hullcast.empty() ? std::string(HULLCAST_BINARY_DIR) + "/app/hullcast" : a.hullcast;
  std::vector<std::string> args = {exe, "studio", "--config", config, "--timeout", std::to_string(int(a.timeout_s))};
  if (!a.track) args.insert(args.end(), {"--without", "track"});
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
  int64_t window0 = 0;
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

  // --- the breakdown ---------------------------------------------------------------
  std::lock_guard lock(obs.mu);
  std::vector<uint64_t> ids;
  for (const auto& [id, n] : obs.native) ids.push_back(id);
  if (ids.size() <= static_cast<size_t>(a.warmup)) {
    std::printf("latency_bench: only %zu mesh frames received; see %s\n", ids.size(), log.c_str());
    return 1;
  }
  const uint64_t first = ids[a.warmup], last = ids.back();

  // Fake camera fills (trigger log): the frame a fill belongs to is the tick
  // before it (software trigger: exposure follows its trigger by < 1 period).
  std::map<std::pair<uint64_t, int>, int64_t> fill;  // (frame id, camera) → fill wall
  {
    std::ifstream in(dir / "triggers.jsonl");
    for (std::string line; std::getline(in, line);) {
      int camera = -1;
      long long wall = 0;
      const size_t c = line.find("\"camera\":"), w = line.find("\"wall_ns\":");
      if (c == std::string::npos || w == std::string::npos) continue;
      if (std::sscanf(line.c_str() + c + 9, "%d", &camera) != 1 || std::sscanf(line.c_str() + w + 10, "%lld", &wall) != 1)
        continue;
      const uint64_t id = static_cast<uint64_t>(wall / kPeriodNs);
      if (id >= first && id <= last) fill[{id, camera}] = wall;
    }
  }

  Row trig_fill{"trigger -> exposure (fake camera fill) [view]"}, fill_recv{"exposure -> host receive (GVSP) [view]"},
      recv_pub{"receive -> view published (silhouette) [view]"}, trig_first{"trigger -> first view received"},
      trig_cap{"trigger -> capture (last view published)"}, cap_asm{"capture -> assembled"},
      asm_rs{"assembled -> recon start"}, recon{"recon start -> end (EPVH)"}, re_pub{"recon end -> published (sequencer)"},
      pub_gw{"published -> gateway received"}, gw{"gateway received -> sent (encode, fan-out)"},
      gw_br{"gateway sent -> browser receive"}, pub_native{"published -> native client receive"},
      t_browser{"TRIGGER -> BROWSER (WebSocket raw)"}, t_native{"trigger -> native client (ZeroMQ), baseline"},
      first_browser{"first view received -> browser (e2e figure)"};
  size_t measured = 0, ws_measured = 0, partial = 0;
  for (uint64_t id : ids) {
    if (id < first) continue;
    const NativeRec& n = obs.native[id];
    const int64_t T = static_cast<int64_t>(id) * kPeriodNs;
    const auto& t = n.times;
    ++measured;
    partial += n.partial ? 1 : 0;
    if (auto v = obs.views.find(id); v != obs.views.end()) {
      for (const ViewRec& r : v->second) {
        if (auto f = fill.find({id, r.camera}); f != fill.end()) {
          trig_fill.ms.push_back(Ms(f->second, T));
          fill_recv.ms.push_back(Ms(r.receive_wall, f->second));
        }
        recv_pub.ms.push_back(Ms(r.publish_wall, r.receive_wall));
      }
    }
    if (t.trigger_wall_ns() > 0) trig_first.ms.push_back(Ms(t.trigger_wall_ns(), T));
    trig_cap.ms.push_back(Ms(t.capture_wall_ns(), T));
    cap_asm.ms.push_back(Ms(t.assembled_wall_ns(), t.capture_wall_ns()));
    asm_rs.ms.push_back(Ms(t.recon_start_wall_ns(), t.assembled_wall_ns()));
    recon.ms.push_back(Ms(t.recon_end_wall_ns(), t.recon_start_wall_ns()));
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
  const uint64_t span = last - first + 1;
  std::printf("\nframes %" PRIu64 "..%" PRIu64 " (%" PRIu64 " triggers): native client received %zu (%.1f %%), "
              "browser %zu (%.1f %%), partial %zu\n",
              first, last, span, measured, 100.0 * measured / span, ws_measured, 100.0 * ws_measured / span, partial);
  std::printf("per-stage latency (wall clock; trigger = frame id x 40 ms, capture frame_id_origin wall):\n");
  for (const Row* r : {&trig_fill, &fill_recv, &recv_pub, &trig_first, &trig_cap, &cap_asm, &asm_rs, &recon, &re_pub,
                       &pub_gw, &gw, &gw_br, &pub_native}) {
    PrintRow(*r);
  }
  std::printf("end to end:\n");
  PrintRow(t_browser);
  PrintRow(t_native);
  PrintRow(first_browser);
  const double p99 = t_browser.ms.empty() ? NAN : server::Percentile(t_browser.ms, 0.99);
  const double p99_native = t_native.ms.empty() ? NAN : server::Percentile(t_native.ms, 0.99);
  std::printf("  figure: trigger-to-browser p50 %.1f ms, p99 %.1f ms (target p99 <= 60 ms: %s); native baseline p99 "
              "%.1f ms (browser/native %.2fx); Kinovis (published) 150-200 ms: p99 is %.2fx of 150 ms\n",
              t_browser.ms.empty() ? NAN : server::Percentile(t_browser.ms, 0.5), p99, p99 <= 60 ? "met" : "NOT met",
              p99_native, p99 / p99_native, p99 / 150.0);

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
    std::printf("CPU over the %.1f s window (%% of one core):", window_s);
    double total = 0;
    for (const auto& [pid, p] : cpu1) {
      const double before = cpu0.count(pid) ? cpu0.at(pid).seconds : 0;
      const double pct = 100.0 * (p.seconds - before) / window_s;
      total += pct;
      std::printf(" %s %.0f%%", p.name.c_str(), pct);
    }
    std::printf(", room total %.0f%%, bench %.0f%%\n", total, 100.0 * (self1 - self0) / window_s);
  }
  std::printf("load average after: %s (2 cores shared with the other engineers)\n", load_after.c_str());
  return 0;
}
