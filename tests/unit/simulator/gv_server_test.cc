// The parts of the GigE Vision server that need no network: options from the
// studio config, the written studio config, the interface-address check. The
// served cameras themselves are tested in tests/integration/sim_gv.
#include "simulator/gv_server.h"

#include <cstdio>
#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace hullcast::sim {
namespace {

using ::testing::HasSubstr;

TEST(ServeOptions, FromTheDefaultRoom) {
  auto config = ParseStudioConfig(DefaultStudioYaml(), "<default>");
  ASSERT_TRUE(config.ok()) << config.status().ToString();
  auto o = ServeOptions::FromConfig(*config);
  ASSERT_TRUE(o.ok()) << o.status().ToString();
  ASSERT_EQ(o->cameras.size(), 8u);
  EXPECT_EQ(o->cameras[0].address, "127.0.0.2");
  EXPECT_EQ(o->cameras[7].address, "127.0.0.9");
  EXPECT_EQ(o->cameras[3].serial, "HC-SIM-03");
  EXPECT_EQ(o->cameras[3].id, "cam03");
  EXPECT_EQ(o->cameras[3].pixel_format, GvPixelFormat::kRGB8);
  EXPECT_DOUBLE_EQ(o->line0_rate_hz, config->frame_rate);
  EXPECT_FALSE(o->faults.any());
}

TEST(ServeOptions, ServeAndFaultSectionsOverride) {
  std::string yaml = DefaultStudioYaml();
  yaml += "";  // the sim section is replaced below
  YAML::Node root = YAML::Load(yaml);
  root["sim"]["serve"]["trigger_poll_hz"] = 400;
  root["sim"]["serve"]["first_frame"] = 12;
  root["sim"]["serve"]["pixel_format"] = "BayerGB8";
  root["sim"]["faults"]["drop_rate"] = 0.5;
  root["cameras"][2]["pixel_format"] = "Mono8";
  YAML::Emitter e;
  e << root;
  auto config = ParseStudioConfig(e.c_str(), "room.yaml");
  ASSERT_TRUE(config.ok()) << config.status().ToString();
  auto o = ServeOptions::FromConfig(*config);
  ASSERT_TRUE(o.ok()) << o.status().ToString();
  EXPECT_DOUBLE_EQ(o->trigger_poll_hz, 400);
  EXPECT_EQ(o->first_frame, 12);
  EXPECT_EQ(o->pixel_format, "BayerGB8");
  EXPECT_EQ(o->cameras[2].pixel_format, GvPixelFormat::kMono8);
  EXPECT_DOUBLE_EQ(o->faults.drop_rate, 0.5);

  root["sim"]["serve"]["trigger_pol_hz"] = 1;
  YAML::Emitter e2;
  e2 << root;
  auto bad = ServeOptions::FromConfig(*ParseStudioConfig(e2.c_str(), "room.yaml"));
  EXPECT_THAT(bad.status().message(), HasSubstr("room.yaml: sim.serve: unknown key 'trigger_pol_hz'"));
}

TEST(ServeOptions, ValidateNamesTheProblem) {
  ServeOptions o;
  EXPECT_TRUE(o.Validate(8).ok());
  o.trigger_poll_hz = 0;
  EXPECT_THAT(o.Validate().message(), HasSubstr("trigger_poll_hz"));
  o = ServeOptions();
  o.line0_rate_hz = 500;  // faster than the device looks at its trigger
  EXPECT_THAT(o.Validate().message(), HasSubstr("line0_rate_hz"));
  o = ServeOptions();
  o.first_address = "127.0.0";
  EXPECT_THAT(o.Validate().message(), HasSubstr("not an IPv4 address"));
  o = ServeOptions();
  o.cameras = {{"cam00", "127.0.0.2", "A"}, {"cam01", "127.0.0.2", "B"}};
  EXPECT_THAT(o.Validate().message(), HasSubstr("used twice"));
  o.cameras = {{"cam00", "127.0.0.2", "SERIAL-NUMBER-TOO-LONG"}};
  EXPECT_THAT(o.Validate().message(), HasSubstr("serial"));
  o = ServeOptions();
  o.pixel_format = "YUV";
  EXPECT_FALSE(o.Validate().ok());
  o = ServeOptions();
  o.faults.outages = {{9, 0, 1, OutageMode::kLink}};
  EXPECT_THAT(o.Validate(8).message(), HasSubstr("camera"));
}

TEST(ServedStudioYaml, ReplacesCamerasAndKeepsTheRest) {
  std::vector<GvCameraSpec> cams = {{"cam00", "127.0.0.40", "HC-SIM-00", GvPixelFormat::kBayerRG8},
                                    {"cam01", "127.0.0.41", "HC-SIM-01", GvPixelFormat::kMono8},
                                    {"cam09", "127.0.0.42", "HC-SIM-09", GvPixelFormat::kRGB8}};
  auto text = ServedStudioYaml("", cams);
  ASSERT_TRUE(text.ok()) << text.status().ToString();
  auto config = ParseStudioConfig(*text, "served");
  ASSERT_TRUE(config.ok()) << config.status().ToString();
  ASSERT_EQ(config->cameras.size(), 3u);
  EXPECT_EQ(config->cameras[0].backend, "aravis");
  EXPECT_EQ(config->cameras[0].address, "127.0.0.40");
  EXPECT_EQ(config->cameras[0].pixel_format, "BayerRG8");
  EXPECT_EQ(config->cameras[0].host, "local");  // kept from the base entry
  EXPECT_EQ(config->cameras[2].host, "local");  // a new entry gets the first host
  EXPECT_EQ(config->cameras[1].serial, "HC-SIM-01");
  const StudioConfig def = DefaultStudioConfig();
  EXPECT_EQ(config->endpoints.capture_pub, def.endpoints.capture_pub);
  EXPECT_EQ(config->room, def.room);
  EXPECT_FALSE(ServedStudioYaml("[1, 2", cams).ok());
}

TEST(ServeOptions, WrittenConfigStartsFromTheRoomsFile) {
  const std::string path = ::testing::TempDir() + "/gv_server_test_room.yaml";
  {
    YAML::Node root = YAML::Load(DefaultStudioYaml());
    root["room"] = "test-room-17";
    YAML::Emitter e;
    e << root;
    std::ofstream(path) << e.c_str();
  }
  auto config = LoadStudioConfig(path);
  ASSERT_TRUE(config.ok()) << config.status().ToString();
  auto o = ServeOptions::FromConfig(*config);
  ASSERT_TRUE(o.ok()) << o.status().ToString();
  auto text = ServedStudioYaml(o->base_config_yaml, {{"cam00", "127.0.0.2", "HC-SIM-00", GvPixelFormat::kRGB8}});
  ASSERT_TRUE(text.ok());
  EXPECT_EQ(ParseStudioConfig(*text, "x")->room, "test-room-17");
  std::remove(path.c_str());
}

TEST(GvServer, RefusesOverlappingAddressesBeforeBinding) {
  PatternFrameSource source(3, 64, 48);
  ServeOptions o;
  o.first_address = "127.0.0.2";
  o.cameras = {{"cam00", "127.0.0.3", "HC-SIM-00", GvPixelFormat::kRGB8}};  // camera 1 is generated at .3
  auto server = GvServer::Start(source, o);
  ASSERT_FALSE(server.ok());
  EXPECT_THAT(server.status().message(), HasSubstr("two cameras at 127.0.0.3"));
}

TEST(CheckInterfaceAddresses, ReportsMissingAddressesAndTheFix) {
  EXPECT_TRUE(CheckInterfaceAddresses({"127.0.0.1"}).ok());
  const Status s = CheckInterfaceAddresses({"127.0.0.1", "127.0.0.254"});
  // 127.0.0.254 is outside what deploy/loopback-aliases adds (2..65).
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.code(), StatusCode::kUnavailable);
  EXPECT_THAT(s.message(), HasSubstr("127.0.0.254"));
  EXPECT_THAT(s.message(), HasSubstr("deploy/loopback-aliases"));
}

}  // namespace
}  // namespace hullcast::sim

namespace hullcast::sim {
namespace {

TEST(ServeOptions, DeviceIsAravisOrHullcast) {
  ServeOptions o;
  EXPECT_EQ(o.device, "hullcast");  // event-driven: no busy trigger poll (gv_device.h)
  EXPECT_TRUE(o.Validate(8).ok());
  o.device = "aravis";
  EXPECT_TRUE(o.Validate(8).ok());
  o.device = "gige";
  EXPECT_THAT(o.Validate().message(), HasSubstr("serve.device"));
  YAML::Node root = YAML::Load(DefaultStudioYaml());
  root["sim"]["serve"]["device"] = "aravis";
  YAML::Emitter e;
  e << root;
  auto parsed = ParseStudioConfig(e.c_str(), "room.yaml");
  ASSERT_TRUE(parsed.ok()) << parsed.status().ToString();
  auto from = ServeOptions::FromConfig(*parsed);
  ASSERT_TRUE(from.ok()) << from.status().ToString();
  EXPECT_EQ(from->device, "aravis");
}

}  // namespace
}  // namespace hullcast::sim
