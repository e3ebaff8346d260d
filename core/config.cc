#include "core/config.h"

#include <fstream>
#include <set>
#include <sstream>

namespace hullcast {
namespace {

// The embedded default room: a simulated 8-camera ring on loopback, every
// endpoint of DESIGN.md §2. Camera i is served by the simulator at 127.0.0.(2+i).
constexpr const char* kDefaultYaml = R"yaml(# hullcast studio configuration: the embedded default room.
room: simulated-8
frame_rate: 25
calibration: ""          # empty: the simulator publishes its own calibration
endpoints:
  capture_pub: tcp://127.0.0.1:7100
  assembler_push: tcp://127.0.0.1:7110
  sequencer_pull: tcp://127.0.0.1:7111
  mesh_pub: tcp://127.0.0.1:7120
  track_pub: tcp://127.0.0.1:7130
  health_pub: tcp://127.0.0.1:7140
  client_pub: tcp://127.0.0.1:7200
  control: tcp://127.0.0.1:7300
  capture_control: tcp://127.0.0.1:7310
  http: http://127.0.0.1:8080
security:
  control_token: hullcast-local
hosts:
  - {name: local, address: 127.0.0.1}
cameras:
  - {id: cam00, backend: aravis, host: local, address: 127.0.0.2, serial: HC-SIM-00}
  - {id: cam01, backend: aravis, host: local, address: 127.0.0.3, serial: HC-SIM-01}
  - {id: cam02, backend: aravis, host: local, address: 127.0.0.4, serial: HC-SIM-02}
  - {id: cam03, backend: aravis, host: local, address: 127.0.0.5, serial: HC-SIM-03}
  - {id: cam04, backend: aravis, host: local, address: 127.0.0.6, serial: HC-SIM-04}
  - {id: cam05, backend: aravis, host: local, address: 127.0.0.7, serial: HC-SIM-05}
  - {id: cam06, backend: aravis, host: local, address: 127.0.0.8, serial: HC-SIM-06}
  - {id: cam07, backend: aravis, host: local, address: 127.0.0.9, serial: HC-SIM-07}
sim:
  motion: handshake
  seed: 1
  num_cameras: 8
  layout: ring
  # 320x240: on a 2-core host the eight simulated cameras, their renderer and
  # the room share the cores; at 640x480 the cameras delivered about 10 of
  # 25 fps and every mesh frame lacked views (4x the pixels to render and to
  # subtract). Real or bigger rooms set their own size.
  width: 320
  height: 240
  frame_rate: 25
  # The first 50 frames show the empty stage, as a real room records before the
  # performers walk in: the capture daemon learns its background from them.
  empty_frames: 50
capture:
  learn_frames: 20
  # Frame ids are wall-clock slots: a restarted capture daemon continues the
  # room's sequence (ids from its own start would begin again at 0, and the
  # recon sequencer would drop them as late).
  frame_id_origin: wall
  # The simulated cameras stamp exposures on this host's clock, as PTP cameras
  # in the room's time base do: frame ids come from the exposure stamps
  # (the default for a room with a sim: section).
  camera_clock: room
  # Green screen with shadows: chroma key and the statistical model together.
  background: {mode: combined}
recon: {}
tracking: {}
server: {}
)yaml";

std::string Where(const std::string& source, const std::string& key) { return source + ": " + key; }

std::string Repr(const YAML::Node& node) {
  if (!node.IsDefined() || node.IsNull()) return "null";
  if (node.IsScalar()) return "'" + node.Scalar() + "'";
  YAML::Emitter e;
  e << YAML::Flow << node;
  return e.c_str();
}

template <typename T>
Status ReadScalar(const YAML::Node& parent, const std::string& key, const std::string& where, T* out) {
  const YAML::Node node = parent[key];
  if (!node.IsDefined() || node.IsNull()) return Status::Ok();
  if (!node.IsScalar()) {
    return InvalidArgumentError(Where(where, key) + ": expected a scalar, got " + Repr(node));
  }
  try {
    *out = node.as<T>();
  } catch (const YAML::Exception&) {
    return InvalidArgumentError(Where(where, key) + ": " + Repr(node) + " is not a valid value");
  }
  return Status::Ok();
}

Status ParseEndpoints(const YAML::Node& node, const std::string& where, Endpoints* e) {
  if (!node.IsDefined() || node.IsNull()) return Status::Ok();
  if (!node.IsMap()) return InvalidArgumentError(where + ": expected a map, got " + Repr(node));
  HC_RETURN_IF_ERROR(CheckKnownKeys(node, {"capture_pub", "assembler_push", "sequencer_pull", "mesh_pub",
                                           "track_pub", "health_pub", "client_pub", "control", "capture_control", "http"},
                                    where));
  HC_RETURN_IF_ERROR(ReadScalar(node, "capture_pub", where, &e->capture_pub));
  HC_RETURN_IF_ERROR(ReadScalar(node, "assembler_push", where, &e->assembler_push));
  HC_RETURN_IF_ERROR(ReadScalar(node, "sequencer_pull", where, &e->sequencer_pull));
  HC_RETURN_IF_ERROR(ReadScalar(node, "mesh_pub", where, &e->mesh_pub));
  HC_RETURN_IF_ERROR(ReadScalar(node, "track_pub", where, &e->track_pub));
  HC_RETURN_IF_ERROR(ReadScalar(node, "health_pub", where, &e->health_pub));
  HC_RETURN_IF_ERROR(ReadScalar(node, "client_pub", where, &e->client_pub));
  HC_RETURN_IF_ERROR(ReadScalar(node, "control", where, &e->control));
  HC_RETURN_IF_ERROR(ReadScalar(node, "capture_control", where, &e->capture_control));
  HC_RETURN_IF_ERROR(ReadScalar(node, "http", where, &e->http));
  return Status::Ok();
}

Status ParseSecurity(const YAML::Node& node, const std::string& where, SecurityConfig* s) {
  if (!node.IsDefined() || node.IsNull()) return Status::Ok();
  if (!node.IsMap()) return InvalidArgumentError(where + ": expected a map, got " + Repr(node));
  HC_RETURN_IF_ERROR(CheckKnownKeys(node, {"server_public_key", "server_secret_key", "client_public_key",
                                           "client_secret_key", "control_token"}, where));
  HC_RETURN_IF_ERROR(ReadScalar(node, "server_public_key", where, &s->server_public_key));
  HC_RETURN_IF_ERROR(ReadScalar(node, "server_secret_key", where, &s->server_secret_key));
  HC_RETURN_IF_ERROR(ReadScalar(node, "client_public_key", where, &s->client_public_key));
  HC_RETURN_IF_ERROR(ReadScalar(node, "client_secret_key", where, &s->client_secret_key));
  HC_RETURN_IF_ERROR(ReadScalar(node, "control_token", where, &s->control_token));
  return Status::Ok();
}

Status ParseCameras(const YAML::Node& node, const std::string& where, std::vector<CameraConfig>* cameras) {
  if (!node.IsDefined() || node.IsNull()) return Status::Ok();
  if (!node.IsSequence()) return InvalidArgumentError(where + ": expected a list, got " + Repr(node));
  for (size_t i = 0; i < node.size(); ++i) {
    const std::string w = where + "[" + std::to_string(i) + "]";
    const YAML::Node c = node[i];
    if (!c.IsMap()) return InvalidArgumentError(w + ": expected a map, got " + Repr(c));
    HC_RETURN_IF_ERROR(CheckKnownKeys(c, {"id", "backend", "host", "address", "serial", "pixel_format",
                                          "calibration"}, w));
    CameraConfig cam;
    HC_RETURN_IF_ERROR(ReadScalar(c, "id", w, &cam.id));
    HC_RETURN_IF_ERROR(ReadScalar(c, "backend", w, &cam.backend));
    HC_RETURN_IF_ERROR(ReadScalar(c, "host", w, &cam.host));
    HC_RETURN_IF_ERROR(ReadScalar(c, "address", w, &cam.address));
    HC_RETURN_IF_ERROR(ReadScalar(c, "serial", w, &cam.serial));
    HC_RETURN_IF_ERROR(ReadScalar(c, "pixel_format", w, &cam.pixel_format));
    HC_RETURN_IF_ERROR(ReadScalar(c, "calibration", w, &cam.calibration));
    cameras->push_back(cam);
  }
  return Status::Ok();
}

Status ParseHosts(const YAML::Node& node, const std::string& where, std::vector<HostConfig>* hosts) {
  if (!node.IsDefined() || node.IsNull()) return Status::Ok();
  if (!node.IsSequence()) return InvalidArgumentError(where + ": expected a list, got " + Repr(node));
  for (size_t i = 0; i < node.size(); ++i) {
    const std::string w = where + "[" + std::to_string(i) + "]";
    const YAML::Node h = node[i];
    if (!h.IsMap()) return InvalidArgumentError(w + ": expected a map, got " + Repr(h));
    HC_RETURN_IF_ERROR(CheckKnownKeys(h, {"name", "address", "endpoints"}, w));
    HostConfig host;
    HC_RETURN_IF_ERROR(ReadScalar(h, "name", w, &host.name));
    HC_RETURN_IF_ERROR(ReadScalar(h, "address", w, &host.address));
    if (h["endpoints"].IsDefined() && !h["endpoints"].IsNull()) {
      Endpoints scratch;  // checks keys and values now, applied by ForHost
      HC_RETURN_IF_ERROR(ParseEndpoints(h["endpoints"], w + ".endpoints", &scratch));
      host.endpoints = YAML::Clone(h["endpoints"]);
    }
    hosts->push_back(host);
  }
  return Status::Ok();
}

bool LooksLikeZmqEndpoint(const std::string& e) {
  return e.rfind("tcp://", 0) == 0 || e.rfind("ipc://", 0) == 0 || e.rfind("inproc://", 0) == 0;
}

}  // namespace

Status CheckKnownKeys(const YAML::Node& map, const std::set<std::string>& known, const std::string& where) {
  for (const auto& kv : map) {
    const std::string key = kv.first.as<std::string>();
    if (!known.count(key)) {
      std::string list;
      for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
      return InvalidArgumentError(where + ": unknown key '" + key + "' (known: " + list + ")");
    }
  }
  return Status::Ok();
}

template <typename T>
Status ReadOptional(const YAML::Node& section, const std::string& key, const std::string& where, T* out) {
  return ReadScalar(section, key, where, out);
}
template Status ReadOptional<int>(const YAML::Node&, const std::string&, const std::string&, int*);
template Status ReadOptional<int64_t>(const YAML::Node&, const std::string&, const std::string&, int64_t*);
template Status ReadOptional<uint64_t>(const YAML::Node&, const std::string&, const std::string&, uint64_t*);
template Status ReadOptional<double>(const YAML::Node&, const std::string&, const std::string&, double*);
template Status ReadOptional<bool>(const YAML::Node&, const std::string&, const std::string&, bool*);
template Status ReadOptional<std::string>(const YAML::Node&, const std::string&, const std::string&, std::string*);

Status StudioConfig::Validate() const {
  const std::string& s = source;
  if (!(frame_rate > 0 && frame_rate <= 1000)) {
    return InvalidArgumentError(Where(s, "frame_rate") + ": " + std::to_string(frame_rate) +
                                " is out of range (0, 1000]");
  }
  std::set<std::string> ids, host_names;
  for (const auto& h : hosts) {
    if (h.name.empty()) return InvalidArgumentError(Where(s, "hosts") + ": a host has no name");
    if (!host_names.insert(h.name).second) {
      return InvalidArgumentError(Where(s, "hosts") + ": duplicate host name '" + h.name + "'");
    }
  }
  for (size_t i = 0; i < cameras.size(); ++i) {
    const auto& c = cameras[i];
    const std::string w = s + ": cameras[" + std::to_string(i) + "]";
    if (c.id.empty()) return InvalidArgumentError(w + ".id: missing");
    if (!ids.insert(c.id).second) return InvalidArgumentError(w + ".id: duplicate camera id '" + c.id + "'");
    if (c.backend != "aravis" && c.backend != "v4l2" && c.backend != "sim") {
      return InvalidArgumentError(w + ".backend: '" + c.backend + "' is not one of aravis, v4l2, sim");
    }
    if (c.backend == "aravis" && c.address.empty() && c.serial.empty()) {
      return InvalidArgumentError(w + ": an aravis camera needs an address or a serial");
    }
    if (c.backend == "v4l2" && c.address.rfind("/dev/", 0) != 0) {
      return InvalidArgumentError(w + ".address: '" + c.address + "' is not a /dev/video* path");
    }
    if (!c.host.empty() && !hosts.empty() && !host_names.count(c.host)) {
      return InvalidArgumentError(w + ".host: '" + c.host + "' is not listed under hosts");
    }
  }
  const std::pair<const char*, const std::string*> eps[] = {
      {"capture_pub", &endpoints.capture_pub}, {"assembler_push", &endpoints.assembler_push},
      {"sequencer_pull", &endpoints.sequencer_pull}, {"mesh_pub", &endpoints.mesh_pub},
      {"track_pub", &endpoints.track_pub}, {"health_pub", &endpoints.health_pub},
      {"client_pub", &endpoints.client_pub}, {"control", &endpoints.control},
      {"capture_control", &endpoints.capture_control}};
  for (const auto& [key, value] : eps) {
    if (!LooksLikeZmqEndpoint(*value)) {
      return InvalidArgumentError(Where(s, std::string("endpoints.") + key) + ": '" + *value +
                                  "' is not a ZeroMQ endpoint (tcp://, ipc:// or inproc://)");
    }
  }
  if (endpoints.http.rfind("http://", 0) != 0) {
    return InvalidArgumentError(Where(s, "endpoints.http") + ": '" + endpoints.http + "' is not an http:// URL");
  }
  const std::string* keys[] = {&security.server_public_key, &security.server_secret_key,
                               &security.client_public_key, &security.client_secret_key};
  const char* key_names[] = {"server_public_key", "server_secret_key", "client_public_key", "client_secret_key"};
  for (int i = 0; i < 4; ++i) {
    if (!keys[i]->empty() && keys[i]->size() != 40) {
      return InvalidArgumentError(Where(s, std::string("security.") + key_names[i]) +
                                  ": a CURVE key is 40 Z85 characters, got " + std::to_string(keys[i]->size()));
    }
  }
  return Status::Ok();
}

Result<StudioConfig> StudioConfig::ForHost(const std::string& name) const {
  if (name.empty() || hosts.empty()) return *this;  // no host list: every daemon sees the room-wide endpoints
  for (const HostConfig& h : hosts) {
    if (h.name != name) continue;
    StudioConfig out = *this;
    HC_RETURN_IF_ERROR(ParseEndpoints(h.endpoints, Where(source, "hosts." + name + ".endpoints"), &out.endpoints));
    HC_RETURN_IF_ERROR(out.Validate());
    return out;
  }
  return NotFoundError(Where(source, "hosts") + ": no host named '" + name + "'");
}

const char* DefaultStudioYaml() { return kDefaultYaml; }

Result<StudioConfig> ParseStudioConfig(const std::string& yaml_text, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::ParserException& e) {
    return InvalidArgumentError(source + ": line " + std::to_string(e.mark.line + 1) + ": " + e.msg);
  } catch (const YAML::Exception& e) {
    return InvalidArgumentError(source + ": " + e.what());
  }
  if (!root.IsMap()) return InvalidArgumentError(source + ": expected a YAML map at the top level");
  StudioConfig config;
  config.source = source;
  HC_RETURN_IF_ERROR(CheckKnownKeys(root, {"room", "frame_rate", "calibration", "cameras", "hosts", "endpoints",
                                           "security", "sim", "capture", "recon", "tracking", "server"}, source));
  HC_RETURN_IF_ERROR(ReadScalar(root, "room", source, &config.room));
  HC_RETURN_IF_ERROR(ReadScalar(root, "frame_rate", source, &config.frame_rate));
  HC_RETURN_IF_ERROR(ReadScalar(root, "calibration", source, &config.calibration));
  HC_RETURN_IF_ERROR(ParseEndpoints(root["endpoints"], source + ": endpoints", &config.endpoints));
  HC_RETURN_IF_ERROR(ParseSecurity(root["security"], source + ": security", &config.security));
  HC_RETURN_IF_ERROR(ParseHosts(root["hosts"], source + ": hosts", &config.hosts));
  HC_RETURN_IF_ERROR(ParseCameras(root["cameras"], source + ": cameras", &config.cameras));
  for (auto [key, node] : {std::pair{"sim", &config.sim}, std::pair{"capture", &config.capture},
                           std::pair{"recon", &config.recon}, std::pair{"tracking", &config.tracking},
                           std::pair{"server", &config.server}}) {
    const YAML::Node n = root[key];
    if (n.IsDefined() && !n.IsNull() && !n.IsMap()) {
      return InvalidArgumentError(Where(source, key) + ": expected a map, got " + Repr(n));
    }
    *node = n.IsDefined() ? YAML::Clone(n) : YAML::Node(YAML::NodeType::Map);
  }
  HC_RETURN_IF_ERROR(config.Validate());
  return config;
}

StudioConfig DefaultStudioConfig() {
  auto r = ParseStudioConfig(kDefaultYaml, "<embedded default>");
  if (!r.ok()) throw std::logic_error("embedded default config is invalid: " + r.status().ToString());
  return std::move(r).value();
}

Result<StudioConfig> LoadStudioConfig(const std::string& path) {
  if (path.empty()) return DefaultStudioConfig();
  std::ifstream in(path, std::ios::binary);
  if (!in) return NotFoundError(path + ": cannot open the studio config");
  std::stringstream ss;
  ss << in.rdbuf();
  return ParseStudioConfig(ss.str(), path);
}

}  // namespace hullcast
