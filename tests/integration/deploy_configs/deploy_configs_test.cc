// deploy/configs are what a studio starts from, so a typo there is a room that
// does not come up: every config must load, every daemon's options must parse
// from it as each host sees it, and in the multi-host room every connecting
// endpoint must name a binding one (and the CURVE keys must be a valid pair).
#include <cstdio>
#include <filesystem>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "capture/capture_daemon.h"
#include "core/config.h"
#include "core/transport.h"
#include "recon/recon_daemon.h"
#include "server/control.h"
#include "server/gateway.h"
#include "tracking/track_service.h"

namespace hullcast {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

const fs::path kConfigs = fs::path(HULLCAST_SOURCE_DIR) / "deploy" / "configs";

std::vector<fs::path> Configs() {
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(kConfigs)) {
    if (e.path().extension() == ".yaml") out.push_back(e.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<std::string> Split(const std::string& list) {
  std::vector<std::string> out;
  std::stringstream ss(list);
  for (std::string item; std::getline(ss, item, ',');) out.push_back(item);
  return out;
}

TEST(DeployConfigs, EveryConfigLoadsForEveryHost) {
  const auto configs = Configs();
  ASSERT_GE(configs.size(), 3u) << "expected simulated, one-host and multi-host configs in " << kConfigs;
  for (const fs::path& path : configs) {
    SCOPED_TRACE(path.string());
    auto room = LoadStudioConfig(path.string());
    ASSERT_TRUE(room.ok()) << room.status().ToString();
    std::vector<std::string> hosts = {""};
    for (const auto& h : room->hosts) hosts.push_back(h.name);
    for (const std::string& host : hosts) {
      SCOPED_TRACE("host " + host);
      auto config = room->ForHost(host);
      ASSERT_TRUE(config.ok()) << config.status().ToString();
      EXPECT_TRUE(capture::CaptureOptions::FromConfig(*config).ok());
      EXPECT_TRUE(recon::ReconOptions::FromConfig(*config).ok());
      EXPECT_TRUE(tracking::TrackServiceOptions::FromConfig(*config).ok());
      auto gateway = server::GatewayOptions::FromConfig(*config);
      EXPECT_TRUE(gateway.ok()) << gateway.status().ToString();
      EXPECT_FALSE(server::ControlOptions::FromConfig(*config).token.empty()) << "the control API needs a token";
      EXPECT_TRUE(transport::CurveFor(config->security, transport::Attach::kConnect).ok());
    }
    // A capture daemon for each host with cameras finds them.
    for (const auto& h : room->hosts) {
      size_t cameras = 0;
      for (const auto& c : room->cameras) cameras += c.host == h.name;
      if (cameras == 0) continue;
      auto options = capture::CaptureOptions::FromConfig(*room->ForHost(h.name));
      ASSERT_TRUE(options.ok());
    }
  }
}

// simulated-room.yaml documents the embedded default: they must not drift apart.
TEST(DeployConfigs, SimulatedRoomIsTheEmbeddedDefault) {
  auto file = LoadStudioConfig((kConfigs / "simulated-room.yaml").string());
  ASSERT_TRUE(file.ok()) << file.status().ToString();
  auto embedded = ParseStudioConfig(DefaultStudioYaml(), "embedded");
  ASSERT_TRUE(embedded.ok());
  EXPECT_EQ(YAML::Dump(YAML::LoadFile((kConfigs / "simulated-room.yaml").string())),
            YAML::Dump(YAML::Load(DefaultStudioYaml())))
      << "regenerate it: hullcast studio --print-config (keep the three header lines)";
}

TEST(DeployConfigs, MultiHostRoomFitsTogether) {
  auto room = LoadStudioConfig((kConfigs / "multi-host.yaml").string());
  ASSERT_TRUE(room.ok()) << room.status().ToString();
  // CURVE: the secret keys belong to the public ones, so servers and clients agree.
  const SecurityConfig& s = room->security;
  ASSERT_TRUE(s.curve_enabled());
  EXPECT_EQ(transport::CurvePublicKey(s.server_secret_key).value_or(""), s.server_public_key);
  EXPECT_EQ(transport::CurvePublicKey(s.client_secret_key).value_or(""), s.client_public_key);
  EXPECT_TRUE(transport::CurveFor(s, transport::Attach::kBind).ok());

  // Every capture host binds its own PUBs on its own address, and the
  // room-wide lists (what the assembler and the gateway connect to) hold
  // exactly those.
  std::set<std::string> capture_pubs, health_pubs;
  for (const auto& h : room->hosts) {
    bool has_cameras = false;
    for (const auto& c : room->cameras) has_cameras |= c.host == h.name;
    if (!has_cameras) continue;
    SCOPED_TRACE(h.name);
    auto seen = room->ForHost(h.name);
    ASSERT_TRUE(seen.ok());
    EXPECT_THAT(seen->endpoints.capture_pub, HasSubstr("//" + h.address + ":"));
    EXPECT_THAT(seen->endpoints.health_pub, HasSubstr("//" + h.address + ":"));
    EXPECT_EQ(Split(seen->endpoints.capture_pub).size(), 1u) << "a host binds one address";
    capture_pubs.insert(seen->endpoints.capture_pub);
    health_pubs.insert(seen->endpoints.health_pub);
  }
  EXPECT_GE(capture_pubs.size(), 2u);
  const auto room_capture = Split(room->endpoints.capture_pub);
  const auto room_health = Split(room->endpoints.health_pub);
  EXPECT_EQ(std::set<std::string>(room_capture.begin(), room_capture.end()), capture_pubs);
  EXPECT_EQ(std::set<std::string>(room_health.begin(), room_health.end()), health_pubs);
  // The pipeline's fixed points are on listed hosts.
  std::set<std::string> addresses;
  for (const auto& h : room->hosts) addresses.insert(h.address);
  for (const std::string* e : {&room->endpoints.assembler_push, &room->endpoints.sequencer_pull,
                               &room->endpoints.mesh_pub, &room->endpoints.track_pub, &room->endpoints.control}) {
    const std::string host = e->substr(6, e->rfind(':') - 6);  // tcp://HOST:PORT
    EXPECT_TRUE(addresses.count(host)) << *e << " is on no listed host";
  }
}

// `hullcast keys` prints a security: section that a config accepts and whose
// keys are valid pairs.
TEST(DeployConfigs, KeysCommandPrintsAUsableSecuritySection) {
  const std::string exe = std::string(HULLCAST_BINARY_DIR) + "/app/hullcast";
  FILE* pipe = popen((exe + " keys").c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::string out;
  char buf[256];
  while (size_t n = fread(buf, 1, sizeof(buf), pipe)) out.append(buf, n);
  ASSERT_EQ(pclose(pipe), 0) << out;
  auto config = ParseStudioConfig(out, "keys output");
  ASSERT_TRUE(config.ok()) << config.status().ToString() << "\n" << out;
  const SecurityConfig& s = config->security;
  EXPECT_EQ(transport::CurvePublicKey(s.server_secret_key).value_or(""), s.server_public_key);
  EXPECT_EQ(transport::CurvePublicKey(s.client_secret_key).value_or(""), s.client_public_key);
  EXPECT_EQ(s.control_token.size(), 48u);
  EXPECT_NE(s.server_public_key, s.client_public_key);
}

}  // namespace
}  // namespace hullcast
