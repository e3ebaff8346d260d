// hullcast serve / monitor as processes: exit codes, output, signals.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <csignal>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <thread>

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include "core/transport.h"
#include "tests/unit/server/http_test_client.h"
#include "tests/unit/server/synthetic_mesh.h"

extern char** environ;

namespace hullcast::server {
namespace {

using ::testing::HasSubstr;

// A child process with stdout+stderr on a pipe.
struct Child {
  pid_t pid = -1;
  int out = -1;
  std::string output;

  static Child Spawn(const std::vector<std::string>& args) {
    Child c;
    int fds[2];
    if (pipe(fds) != 0) return c;
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, fds[1], 1);
    posix_spawn_file_actions_adddup2(&actions, fds[1], 2);
    posix_spawn_file_actions_addclose(&actions, fds[0]);
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    if (posix_spawn(&c.pid, args[0].c_str(), &actions, nullptr, argv.data(), environ) != 0) c.pid = -1;
    posix_spawn_file_actions_destroy(&actions);
    close(fds[1]);
    c.out = fds[0];
    return c;
  }
  // Reads available output until `pred(output)` or the deadline.
  template <typename Pred>
  bool ReadUntil(std::chrono::milliseconds budget, Pred pred) {
    Deadline d(budget);
    while (!d.Expired()) {
      if (pred(output)) return true;
      fd_set set;
      FD_ZERO(&set);
      FD_SET(out, &set);
      timeval tv{0, 50000};
      if (select(out + 1, &set, nullptr, nullptr, &tv) > 0) {
        char buf[4096];
        const ssize_t n = read(out, buf, sizeof buf);
        if (n <= 0) return pred(output);
        output.append(buf, n);
      }
    }
    return pred(output);
  }
  int Wait() {
    ReadUntil(std::chrono::seconds(30), [](const std::string&) { return false; });
    int status = 0;
    waitpid(pid, &status, 0);
    close(out);
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  }
};

TEST(MonitorCli, BadEndpointFailsWithAMessage) {
  Child c = Child::Spawn({HULLCAST_EXE, "monitor", "--endpoint", "tcp://127.0.0.1"});
  ASSERT_GT(c.pid, 0);
  EXPECT_EQ(c.Wait(), 2);
  EXPECT_THAT(c.output, HasSubstr("hullcast monitor:"));
  EXPECT_THAT(c.output, HasSubstr("tcp://127.0.0.1"));
}

TEST(MonitorCli, CountsJsonMessagesAndExitsZero) {
  auto pub = transport::Bind(zmq::socket_type::pub, "tcp://127.0.0.1:*");
  ASSERT_TRUE(pub.ok());
  Child c = Child::Spawn({HULLCAST_EXE, "monitor", "--endpoint", transport::LastEndpoint(pub.value()), "--topic",
                          "mesh", "--count", "5", "--json", "--timeout", "30"});
  ASSERT_GT(c.pid, 0);
  const TriangleMesh mesh = testing::SyntheticBody(0, 6, 8);
  uint64_t id = 0;
  // Publish until the monitor has printed its five lines (slow joiner).
  c.ReadUntil(std::chrono::seconds(30), [&](const std::string& out) {
    (void)transport::Send(pub.value(), "mesh", testing::SyntheticMeshFrame(++id, WallNanos(), mesh));
    return std::count(out.begin(), out.end(), '\n') >= 5;
  });
  EXPECT_EQ(c.Wait(), 0) << c.output;
  std::istringstream lines(c.output);
  std::string line;
  int n = 0;
  while (std::getline(lines, line)) {
    EXPECT_THAT(line, HasSubstr("\"topic\":\"mesh\""));
    EXPECT_THAT(line, HasSubstr("\"end_to_end\":"));
    ++n;
  }
  EXPECT_EQ(n, 5);
}

TEST(ServeCli, ServesAndStopsOnSigterm) {
  auto upstream = transport::Bind(zmq::socket_type::pub, "tcp://127.0.0.1:*");
  ASSERT_TRUE(upstream.ok());
  const std::string config_path = std::string(HULLCAST_BINARY_DIR) + "/server_cli_test.yaml";
  {
    std::ofstream f(config_path);
    f << "room: cli-test\nendpoints:\n  mesh_pub: " << transport::LastEndpoint(upstream.value())
      << "\n  track_pub: tcp://127.0.0.1:1\n  health_pub: tcp://127.0.0.1:1\n"
      << "  client_pub: tcp://127.0.0.1:*\n  http: http://127.0.0.1:0\n"
      << "cameras: []\nserver: {client_queue: 2}\n";
  }
  Child c = Child::Spawn({HULLCAST_EXE, "serve", "--config", config_path});
  ASSERT_GT(c.pid, 0);
  ASSERT_TRUE(c.ReadUntil(std::chrono::seconds(30), [](const std::string& out) {
    return out.find("native clients") != std::string::npos;
  })) << c.output;
  const size_t at = c.output.find("viewer http://127.0.0.1:");
  ASSERT_NE(at, std::string::npos) << c.output;
  const int port = std::atoi(c.output.c_str() + at + std::string("viewer http://127.0.0.1:").size());
  ASSERT_GT(port, 0);
  auto metrics = testing::HttpRequest(static_cast<uint16_t>(port), "GET", "/metrics");
  EXPECT_EQ(metrics.status, 200u);
  EXPECT_THAT(metrics.body, HasSubstr("hullcast_gateway_ws_clients 0"));
  EXPECT_EQ(testing::HttpRequest(static_cast<uint16_t>(port), "GET", "/").status, 200u);
  kill(c.pid, SIGTERM);
  EXPECT_EQ(c.Wait(), 0) << c.output;
  EXPECT_THAT(c.output, HasSubstr("hullcast serve: stopped"));
}

TEST(ServeCli, BadConfigIsAnError) {
  const std::string config_path = std::string(HULLCAST_BINARY_DIR) + "/server_cli_bad.yaml";
  {
    std::ofstream f(config_path);
    f << "server: {no_such_key: 1}\n";
  }
  Child c = Child::Spawn({HULLCAST_EXE, "serve", "--config", config_path});
  ASSERT_GT(c.pid, 0);
  EXPECT_EQ(c.Wait(), 2);
  EXPECT_THAT(c.output, HasSubstr("no_such_key"));
}

}  // namespace
}  // namespace hullcast::server
