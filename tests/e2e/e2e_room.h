// Shared pieces of the end-to-end tests: a simulated 8-camera room config on
// its own ports and loopback addresses (so rooms of different tests never
// share a socket), spawning `hullcast` with its output in a log file, and
// reading files back.
#pragma once

#include <sys/types.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace hullcast::e2e {

// Endpoints at base_port + 0..7 (capture_pub, assembler_push, sequencer_pull,
// mesh_pub, track_pub, health_pub, client_pub, control), http at base_port + 8
// and capture_control at base_port + 9; camera i at 127.0.0.<first_address + i>.
// `capture_extra` is appended inside the capture: map ("frame_id_origin: wall").
inline std::string RoomYaml(int base_port, int first_address, const std::string& background_dir,
                            const std::string& capture_extra = {}) {
  std::ostringstream y;
  y << "room: e2e\nframe_rate: 25\nendpoints:\n";
  const char* names[] = {"capture_pub", "assembler_push", "sequencer_pull", "mesh_pub", "track_pub",
                         "health_pub", "client_pub", "control"};
  for (int i = 0; i < 8; ++i) y << "  " << names[i] << ": tcp://127.0.0.1:" << base_port + i << "\n";
  y << "  http: http://127.0.0.1:" << base_port + 8 << "\n";
  y << "  capture_control: tcp://127.0.0.1:" << base_port + 9 << "\n";
  y << "security: {control_token: e2e-token}\nhosts:\n  - {name: local, address: 127.0.0.1}\ncameras:\n";
  for (int i = 0; i < 8; ++i) {
    char id[16], serial[16];
    std::snprintf(id, sizeof(id), "cam%02d", i);
    std::snprintf(serial, sizeof(serial), "HC-E2E-%02d", i);
    y << "  - {id: " << id << ", backend: aravis, host: local, address: 127.0.0." << first_address + i
      << ", serial: " << serial << "}\n";
  }
  y << "sim: {motion: handshake, seed: 7, num_cameras: 8, layout: ring, width: 320, height: 240, frame_rate: 25, "
       "empty_frames: 50}\n";
  y << "capture: {learn_frames: 20, background_dir: '" << background_dir << "', background: {mode: combined}"
    << (capture_extra.empty() ? "" : ", " + capture_extra) << "}\n";
  return y.str();
}

// Runs `args` (args[0] the program) with stdout and stderr into `log_path`.
inline pid_t Spawn(const std::vector<std::string>& args, const std::string& log_path) {
  const pid_t pid = fork();
  if (pid == 0) {
    FILE* f = std::freopen(log_path.c_str(), "w", stdout);
    (void)f;
    dup2(STDOUT_FILENO, STDERR_FILENO);
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    _exit(127);
  }
  return pid;
}

inline std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline std::string Tail(const std::string& s, size_t n = 4000) { return s.substr(s.size() > n ? s.size() - n : 0); }

inline double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(p * (v.size() - 1) + 0.5))];
}

}  // namespace hullcast::e2e
