// Gateway bench (issue 6, acceptance 7 "bytes per mesh frame raw vs Draco"):
// for each WebSocket encoding (raw, draco, and the JSON baseline) in turn,
// an in-process gateway is fed 25 fps synthetic meshes and one WebSocket
// client measures publish → client latency from the frame's stamps; the
// bytes per frame and the encode time are measured on the same frames.
// Same process, same machine state: the ratios are the figure.
#include <cstdio>
#include <thread>

#include "core/log.h"
#include "core/transport.h"
#include "server/gateway.h"
#include "server/monitor.h"
#include "server/ws_frame.h"
#include "tests/unit/server/synthetic_mesh.h"
#include "tests/unit/server/ws_test_client.h"

using namespace hullcast;
using namespace hullcast::server;

namespace {

struct Figures {
  double p50 = 0, p99 = 0, received = 0, bytes = 0, encode_ms = 0;
};

Figures RunEncoding(const std::string& encoding, int frames, int rings, int segments) {
  Figures f;
  auto upstream = transport::Bind(zmq::socket_type::pub, "tcp://127.0.0.1:*");
  if (!upstream.ok()) return f;
  GatewayOptions o;
  o.mesh_endpoint = transport::LastEndpoint(upstream.value());
  o.track_endpoint.clear();
  o.health_endpoint.clear();
  o.client_pub.clear();
  o.http_port = 0;
  auto gw = Gateway::Start(o);
  if (!gw.ok()) {
    std::fprintf(stderr, "%s\n", gw.status().ToString().c_str());
    return f;
  }
  testing::WsClientPool pool(1);
  if (!pool.Add(gw.value()->http_port(), encoding).ok()) return f;
  std::vector<TriangleMesh> meshes;
  for (int i = 0; i < 8; ++i) meshes.push_back(testing::SyntheticBody(i, rings, segments));
  // Warm-up until the client sees frames (slow joiner), then measure.
  uint64_t id = 1;
  Deadline warm(std::chrono::seconds(10));
  while (pool.MeshCount(0) == 0 && !warm.Expired()) {
    (void)transport::Send(upstream.value(), "mesh", testing::SyntheticMeshFrame(id++, WallNanos(), meshes[0]));
    std::this_thread::sleep_for(std::chrono::milliseconds(40));  // warm-up frames at 25 fps until the client sees one
  }
  const uint64_t first = id;
  auto next = std::chrono::steady_clock::now();
  for (int i = 0; i < frames; ++i, ++id) {
    std::this_thread::sleep_until(next);
    (void)transport::Send(upstream.value(), "mesh", testing::SyntheticMeshFrame(id, WallNanos(), meshes[id % 8]));
    next += std::chrono::milliseconds(40);
  }
  Deadline drain(std::chrono::seconds(3));
  while (!drain.Expired() && pool.Snapshot(0).frame_ids.back() < id - 1)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));  // polling interval inside the drain deadline
  const auto rec = pool.Snapshot(0);
  std::vector<double> lat;
  double bytes = 0;
  size_t n = 0;
  for (size_t i = 0; i < rec.frame_ids.size(); ++i) {
    if (rec.frame_ids[i] < first) continue;
    ++n;
    bytes += rec.bytes[i];
    if (i < rec.publish_to_client_ms.size()) lat.push_back(rec.publish_to_client_ms[i]);
  }
  f.p50 = Percentile(lat, 0.5);
  f.p99 = Percentile(lat, 0.99);
  f.received = double(n) / frames;
  f.bytes = n ? bytes / n : 0;
  // Encode cost on the same meshes, outside the gateway.
  const auto frame = testing::SyntheticMeshFrame(1, WallNanos(), meshes[1]);
  const WsStamps stamps = StampsFromTimes(frame.times());
  Stopwatch sw;
  const int reps = 20;
  for (int r = 0; r < reps; ++r) {
    if (encoding == "raw") (void)EncodeWsMesh(frame, stamps);
    else if (encoding == "draco") (void)EncodeWsMeshDraco(frame, stamps);
    else (void)EncodeJsonMesh(frame, stamps);
  }
  f.encode_ms = sw.ElapsedMs() / reps;
  pool.Shutdown();
  return f;
}

}  // namespace

int main(int argc, char** argv) {
  const int frames = argc > 1 ? std::atoi(argv[1]) : 100;
  hullcast::SetLogLevels("warn");
  for (auto [rings, segments] : {std::pair{50, 60}, std::pair{100, 120}}) {
    const TriangleMesh mesh = testing::SyntheticBody(0, rings, segments);
    const auto frame = testing::SyntheticMeshFrame(1, 0, mesh);
    std::printf("mesh %zu vertices, %zu faces (protobuf MeshFrame %zu bytes); %d frames at 25 fps per encoding\n",
                mesh.num_vertices(), mesh.num_faces(), frame.ByteSizeLong(), frames);
    const Figures json = RunEncoding("json", frames, rings, segments);
    const Figures raw = RunEncoding("raw", frames, rings, segments);
    const Figures draco = RunEncoding("draco", frames, rings, segments);
    auto row = [&](const char* name, const Figures& f) {
      std::printf("  %-15s bytes/frame %9.0f (%5.2fx of JSON)  encode %7.3f ms  publish->client p50 %7.2f ms  p99 %7.2f ms  received %5.1f %%\n",
                  name, f.bytes, f.bytes / json.bytes, f.encode_ms, f.p50, f.p99, 100 * f.received);
    };
    row("json (baseline)", json);
    row("raw", raw);
    row("draco", draco);
    std::printf("  raw/draco bytes ratio %.2f; p99 latency raw vs JSON baseline %.2fx, draco vs JSON %.2fx\n",
                raw.bytes / draco.bytes, raw.p99 / json.p99, draco.p99 / json.p99);
  }
  return 0;
}
