// Studio configuration (YAML): the room's cameras, hosts, endpoints and one
// section of options per stage. Stage sections stay YAML nodes here so each stage
// parses them into its own Options struct (with Validate()) without core knowing
// every stage. Without --config, the embedded default describes a simulated
// 8-camera room on loopback with the endpoints of DESIGN.md §2.
#pragma once

#include <set>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "core/status.h"

namespace hullcast {

struct Endpoints {
  std::string capture_pub = "tcp://127.0.0.1:7100";     // capture → recon, PUB/SUB topic = camera id
  // Assembler → workers: the assembler binds a ROUTER, each worker connects a
  // DEALER and reports its free slots; ViewSets go to the least-loaded worker
  // (recon/assembler_dispatch.h; ROUTER/DEALER since 0e525b5, DESIGN.md §2's
  // table still says PUSH/PULL). The key keeps its old name for configs.
  std::string assembler_push = "tcp://127.0.0.1:7110";
  std::string sequencer_pull = "tcp://127.0.0.1:7111";  // workers → sequencer, PUSH/PULL
  std::string mesh_pub = "tcp://127.0.0.1:7120";        // recon → tracking, server; topic "mesh"
  std::string track_pub = "tcp://127.0.0.1:7130";       // tracking → server; topic "track"
  // DESIGN.md §2 names tcp://*:7200 for a studio serving other hosts; the default
  // room binds loopback only (deploy/ configs for several hosts set the wildcard).
  std::string client_pub = "tcp://127.0.0.1:7200";      // server → native clients
  std::string control = "tcp://127.0.0.1:7300";         // ROUTER/DEALER control API
  // Control API → capture hosts: the server binds a PUB, each capture daemon
  // SUBs to topics "control.all" and "control.<camera id>" (learn background).
  std::string capture_control = "tcp://127.0.0.1:7310";
  std::string http = "http://127.0.0.1:8080";           // browser viewer
  std::string health_pub = "tcp://127.0.0.1:7140";      // capture/recon health → server
};

// CURVE keys (Z85, 40 characters each); empty = plain TCP (loopback only).
struct SecurityConfig {
  std::string server_public_key;
  std::string server_secret_key;
  std::string client_public_key;
  std::string client_secret_key;
  std::string control_token;
  bool curve_enabled() const { return !server_public_key.empty(); }
};

struct CameraConfig {
  std::string id;           // stable name, also the PUB topic: "cam00"
  std::string backend;      // "aravis" | "v4l2" | "sim"
  std::string host;         // which capture host runs it
  std::string address;      // GigE: IP address; v4l2: /dev/videoN
  std::string serial;       // Aravis serial (opening by serial when set)
  std::string pixel_format = "RGB8";
  std::string calibration;  // path of its calibration file, empty = from `calibration`
};

struct HostConfig {
  std::string name;
  std::string address;
  // Endpoints seen from this host, over the room-wide ones (same keys as
  // `endpoints:`). A capture host binds its own capture_pub and health_pub on
  // its address while the assembler and the gateway connect to the list of all
  // of them (core/transport.h: comma-separated peers).
  YAML::Node endpoints;
};

struct StudioConfig {
  std::string source;  // file path, or "<embedded default>"
  std::string room = "hullcast";
  double frame_rate = 25.0;
  std::string calibration;  // studio calibration file (all cameras by id), may be empty
  std::vector<CameraConfig> cameras;
  std::vector<HostConfig> hosts;
  Endpoints endpoints;
  SecurityConfig security;
  // Stage sections, parsed by their stage. Null nodes when absent.
  YAML::Node sim, capture, recon, tracking, server;

  // Names the offending key and value: "studio.yaml: cameras[3].backend: 'gige' is not one of aravis, v4l2, sim".
  Status Validate() const;
  // The config as daemons of host `name` see it: that host's endpoint
  // overrides applied. NotFound when `hosts` is not empty and no host has that
  // name; an empty name or an empty host list returns the config unchanged.
  Result<StudioConfig> ForHost(const std::string& name) const;
};

// The embedded default room as YAML text (also written by `hullcast studio --print-config`).
const char* DefaultStudioYaml();
StudioConfig DefaultStudioConfig();
// Parses YAML text; `source` names the file in error messages.
Result<StudioConfig> ParseStudioConfig(const std::string& yaml_text, const std::string& source);
// Reads and parses a file; an empty path gives the embedded default.
Result<StudioConfig> LoadStudioConfig(const std::string& path);

// Refuses a key of `map` that is not in `known`, naming `where` and listing the
// known keys (typos in a stage section would otherwise be silently ignored).
Status CheckKnownKeys(const YAML::Node& map, const std::set<std::string>& known, const std::string& where);

// Helpers for stage sections: read an optional scalar with a typed error that
// names source, key path and value.
template <typename T>
Status ReadOptional(const YAML::Node& section, const std::string& key, const std::string& where, T* out);

}  // namespace hullcast
