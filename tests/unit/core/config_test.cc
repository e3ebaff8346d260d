#include "core/config.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace hullcast {
namespace {

using ::testing::HasSubstr;

TEST(ConfigTest, EmbeddedDefaultIsAnEightCameraLoopbackRoom) {
  StudioConfig c = DefaultStudioConfig();
  EXPECT_EQ(c.cameras.size(), 8u);
  EXPECT_EQ(c.endpoints.capture_pub, "tcp://127.0.0.1:7100");
  EXPECT_EQ(c.endpoints.assembler_push, "tcp://127.0.0.1:7110");
  EXPECT_EQ(c.endpoints.sequencer_pull, "tcp://127.0.0.1:7111");
  EXPECT_EQ(c.endpoints.mesh_pub, "tcp://127.0.0.1:7120");
  EXPECT_EQ(c.endpoints.track_pub, "tcp://127.0.0.1:7130");
  EXPECT_EQ(c.endpoints.client_pub, "tcp://127.0.0.1:7200");
  EXPECT_EQ(c.endpoints.control, "tcp://127.0.0.1:7300");
  EXPECT_EQ(c.endpoints.http, "http://127.0.0.1:8080");
  for (const auto& cam : c.cameras) {
    EXPECT_EQ(cam.backend, "aravis");
    EXPECT_THAT(cam.address, ::testing::StartsWith("127.0.0."));
  }
  EXPECT_TRUE(c.sim.IsMap());
  EXPECT_EQ(c.sim["num_cameras"].as<int>(), 8);
  EXPECT_TRUE(LoadStudioConfig("").ok());
}

Status ErrorOf(const std::string& yaml) {
  auto r = ParseStudioConfig(yaml, "studio.yaml");
  return r.ok() ? Status::Ok() : r.status();
}

TEST(ConfigTest, ErrorsNameFileKeyAndValue) {
  Status s = ErrorOf("cameras:\n  - {id: a, backend: gige, address: 1.2.3.4}\n");
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("studio.yaml"));
  EXPECT_THAT(s.message(), HasSubstr("cameras[0].backend"));
  EXPECT_THAT(s.message(), HasSubstr("'gige'"));

  s = ErrorOf("frame_rate: fast\n");
  EXPECT_THAT(s.message(), HasSubstr("frame_rate"));
  EXPECT_THAT(s.message(), HasSubstr("'fast'"));

  s = ErrorOf("frame_rate: -3\n");
  EXPECT_THAT(s.message(), HasSubstr("out of range"));

  s = ErrorOf("endpoints:\n  mesh_pub: localhost:7120\n");
  EXPECT_THAT(s.message(), HasSubstr("endpoints.mesh_pub"));
  EXPECT_THAT(s.message(), HasSubstr("localhost:7120"));

  s = ErrorOf("cameras:\n  - {id: a, backend: v4l2, address: /dev/video0}\n  - {id: a, backend: v4l2, address: /dev/video1}\n");
  EXPECT_THAT(s.message(), HasSubstr("duplicate camera id 'a'"));

  s = ErrorOf("camras: []\n");
  EXPECT_THAT(s.message(), HasSubstr("unknown key 'camras'"));

  s = ErrorOf("cameras: [\n");
  EXPECT_THAT(s.message(), HasSubstr("studio.yaml: line"));

  s = ErrorOf("- just\n- a list\n");
  EXPECT_THAT(s.message(), HasSubstr("top level"));

  s = ErrorOf("security: {server_public_key: short}\n");
  EXPECT_THAT(s.message(), HasSubstr("security.server_public_key"));

  s = ErrorOf("sim: 3\n");
  EXPECT_THAT(s.message(), HasSubstr("sim"));
}

TEST(ConfigTest, MissingFileNamesThePath) {
  auto r = LoadStudioConfig("/nonexistent/room.yaml");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kNotFound);
  EXPECT_THAT(r.status().message(), HasSubstr("/nonexistent/room.yaml"));
}

TEST(ConfigTest, StageSectionsAreKeptForTheirStage) {
  auto r = ParseStudioConfig("recon:\n  workers: 3\n  min_cameras: 6\n", "x.yaml");
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  int workers = 0;
  ASSERT_TRUE(ReadOptional(r->recon, "workers", "x.yaml: recon", &workers).ok());
  EXPECT_EQ(workers, 3);
  double bad = 0;
  YAML::Node n = YAML::Load("min_cameras: many");
  Status s = ReadOptional(n, "min_cameras", "x.yaml: recon", &bad);
  EXPECT_THAT(s.message(), HasSubstr("x.yaml: recon: min_cameras: 'many'"));
}

TEST(ConfigTest, HostEndpointOverrides) {
  const char* yaml = R"(
endpoints:
  capture_pub: tcp://10.0.0.11:7100,tcp://10.0.0.12:7100
hosts:
  - name: capture-a
    address: 10.0.0.11
    endpoints: {capture_pub: "tcp://10.0.0.11:7100", health_pub: "tcp://10.0.0.11:7140"}
  - {name: recon, address: 10.0.0.20}
)";
  auto r = ParseStudioConfig(yaml, "multi.yaml");
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->endpoints.capture_pub, "tcp://10.0.0.11:7100,tcp://10.0.0.12:7100");
  auto a = r->ForHost("capture-a");
  ASSERT_TRUE(a.ok()) << a.status().ToString();
  EXPECT_EQ(a->endpoints.capture_pub, "tcp://10.0.0.11:7100");
  EXPECT_EQ(a->endpoints.health_pub, "tcp://10.0.0.11:7140");
  EXPECT_EQ(a->endpoints.mesh_pub, r->endpoints.mesh_pub);
  auto recon = r->ForHost("recon");
  ASSERT_TRUE(recon.ok());
  EXPECT_EQ(recon->endpoints.capture_pub, r->endpoints.capture_pub);
  EXPECT_EQ(r->ForHost("").value().endpoints.capture_pub, r->endpoints.capture_pub);
  auto missing = r->ForHost("capture-z");
  EXPECT_EQ(missing.status().code(), StatusCode::kNotFound);
  EXPECT_THAT(missing.status().message(), HasSubstr("capture-z"));
  // Overrides are checked when the file is read.
  auto bad = ParseStudioConfig("hosts:\n  - {name: a, endpoints: {capture_pubb: tcp://x:1}}\n", "bad.yaml");
  ASSERT_FALSE(bad.ok());
  EXPECT_THAT(bad.status().message(), HasSubstr("hosts[0].endpoints"));
  EXPECT_THAT(bad.status().message(), HasSubstr("capture_pubb"));
}

}  // namespace
}  // namespace hullcast
