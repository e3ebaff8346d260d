#include "server/monitor.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <sstream>
#include <thread>

#include "core/transport.h"
#include "tests/unit/server/synthetic_mesh.h"

namespace hullcast::server {
namespace {

using ::testing::HasSubstr;

TEST(Monitor, DescribeMeshLatencies) {
  const int64_t published = 2'000'000'000'000'000'000;
  auto frame = testing::SyntheticMeshFrame(17, published, testing::SyntheticBody(0, 6, 8));
  const std::string bytes = frame.SerializeAsString();
  MessageInfo info = DescribeMessage("mesh", bytes, published + 4'000'000);
  EXPECT_TRUE(info.parsed);
  EXPECT_EQ(info.frame_id, 17u);
  EXPECT_EQ(info.bytes, bytes.size());
  EXPECT_EQ(info.encoding, "raw");
  std::map<std::string, double> l(info.latencies_ms.begin(), info.latencies_ms.end());
  EXPECT_NEAR(l.at("trigger_to_capture"), 8.0, 1e-9);
  EXPECT_NEAR(l.at("recon_end_to_published"), 1.0, 1e-9);
  EXPECT_NEAR(l.at("published_to_received"), 4.0, 1e-9);
  EXPECT_NEAR(l.at("end_to_end"), 34.0, 1e-9);
  const std::string json = MessageInfoJson(info);
  EXPECT_THAT(json, HasSubstr("\"topic\":\"mesh\""));
  EXPECT_THAT(json, HasSubstr("\"frame_id\":17"));
  EXPECT_THAT(json, HasSubstr("\"end_to_end\":34.000"));
}

TEST(Monitor, GarbageIsReportedNotFatal) {
  MessageInfo info = DescribeMessage("mesh", "\xff\xff\xff", 0);
  EXPECT_FALSE(info.parsed);
  EXPECT_FALSE(info.error.empty());
  MessageInfo other = DescribeMessage("cam03", "xyz", 0);
  EXPECT_EQ(other.bytes, 3u);
  EXPECT_TRUE(other.error.empty());
}

TEST(Monitor, StreamStatsLine) {
  StreamStats s;
  for (uint64_t id : {1, 2, 3, 6, 7}) {  // ids 4 and 5 missing
    MessageInfo i;
    i.topic = "mesh";
    i.bytes = 2048;
    i.has_frame_id = true;
    i.frame_id = id;
    i.latencies_ms = {{"end_to_end", double(id)}};
    s.Add(i);
  }
  const std::string line = s.ReportLine("mesh", 0.5);
  EXPECT_THAT(line, HasSubstr("mesh: 10.0 fps"));
  EXPECT_THAT(line, HasSubstr("p50 3.00"));
  EXPECT_THAT(line, HasSubstr("p99 7.00"));
  EXPECT_THAT(line, HasSubstr("size mean 2.0 KiB"));
  EXPECT_THAT(line, HasSubstr("frame-id gaps 2"));
  EXPECT_EQ(s.total(), 5u);
}

TEST(Monitor, Percentile) {
  EXPECT_TRUE(std::isnan(Percentile({}, 0.5)));
  std::vector<double> v;
  for (int i = 1; i <= 100; ++i) v.push_back(i);
  EXPECT_EQ(Percentile(v, 0.5), 50);
  EXPECT_EQ(Percentile(v, 0.99), 99);
  EXPECT_EQ(Percentile(v, 1.0), 100);
  EXPECT_EQ(Percentile(v, 0.0), 1);
}

TEST(Monitor, BadEndpointIsAnError) {
  std::atomic<bool> stop{false};
  std::ostringstream out;
  MonitorOptions o;
  o.endpoint = "not-an-endpoint";
  EXPECT_FALSE(RunMonitor(o, out, stop).ok());
  o.endpoint = "tcp://127.0.0.1";  // no port
  EXPECT_FALSE(RunMonitor(o, out, stop).ok());
  o.endpoint.clear();
  EXPECT_FALSE(RunMonitor(o, out, stop).ok());
}

TEST(Monitor, TimeoutWithoutMessages) {
  auto pub = transport::Bind(zmq::socket_type::pub, "tcp://127.0.0.1:*");
  ASSERT_TRUE(pub.ok());
  std::atomic<bool> stop{false};
  std::ostringstream out;
  MonitorOptions o;
  o.endpoint = transport::LastEndpoint(pub.value());
  o.timeout = std::chrono::milliseconds(200);
  const Status st = RunMonitor(o, out, stop);
  EXPECT_EQ(st.code(), StatusCode::kDeadlineExceeded);
}

TEST(Monitor, CountsJsonLinesAndStops) {
  auto pub = transport::Bind(zmq::socket_type::pub, "tcp://127.0.0.1:*");
  ASSERT_TRUE(pub.ok());
  std::atomic<bool> stop{false}, done{false};
  std::ostringstream out;
  MonitorOptions o;
  o.endpoint = transport::LastEndpoint(pub.value());
  o.topics = {"mesh"};
  o.count = 5;
  o.json = true;
  o.timeout = std::chrono::seconds(20);
  Status result;
  std::thread t([&] {
    result = RunMonitor(o, out, stop);
    done = true;
  });
  const TriangleMesh mesh = testing::SyntheticBody(0, 6, 8);
  Deadline d(std::chrono::seconds(20));
  uint64_t id = 0;
  while (!done && !d.Expired()) {
    ASSERT_TRUE(transport::Send(pub.value(), "mesh", testing::SyntheticMeshFrame(++id, WallNanos(), mesh)).ok());
    ASSERT_TRUE(transport::SendBytes(pub.value(), "track-not-subscribed", "x").ok());
    std::this_thread::sleep_for(std::chrono::milliseconds(10));  // publisher pacing (100 Hz) until the monitor is done or the deadline
  }
  stop = true;
  t.join();
  EXPECT_TRUE(result.ok()) << result.ToString();
  std::istringstream lines(out.str());
  std::string line;
  int n = 0;
  while (std::getline(lines, line)) {
    EXPECT_THAT(line, HasSubstr("\"topic\":\"mesh\""));
    ++n;
  }
  EXPECT_EQ(n, 5);
}

}  // namespace
}  // namespace hullcast::server
