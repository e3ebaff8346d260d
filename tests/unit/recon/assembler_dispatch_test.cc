// Least-loaded dispatch bookkeeping (recon/assembler_dispatch.h): which
// worker gets the next ViewSet, from the workers' reports alone.
#include "recon/assembler_dispatch.h"

#include <map>
#include <random>

#include <gtest/gtest.h>

namespace hullcast::recon {
namespace {

constexpr int64_t kMs = 1'000'000;

TEST(WorkerReport, FormatAndParseRoundTrip) {
  const WorkerReport r{123456789012ull, 3};
  auto p = ParseWorkerReport(FormatWorkerReport(r));
  ASSERT_TRUE(p.ok()) << p.status().ToString();
  EXPECT_EQ(p->finished, r.finished);
  EXPECT_EQ(p->capacity, r.capacity);
}

TEST(WorkerReport, BadPayloadsAreErrors) {
  for (const char* bad : {"", "1", "1 ", " 1 1", "1 0", "1 2000", "x 1", "1 1 1", "-1 1", "1 -1", "1 1x"}) {
    EXPECT_FALSE(ParseWorkerReport(bad).ok()) << "'" << bad << "'";
  }
}

TEST(WorkerDispatch, NoWorkerNoPick) {
  WorkerDispatch d;
  EXPECT_FALSE(d.Pick().has_value());
  EXPECT_EQ(d.FreeSlots(), 0u);
}

TEST(WorkerDispatch, BusyWorkerIsSkippedForTheIdleOne) {
  WorkerDispatch d;
  d.OnReport("a", {0, 1}, 0);
  d.OnReport("b", {0, 1}, 0);
  auto first = d.Pick();
  ASSERT_TRUE(first.has_value());
  d.OnSent(*first, 1 * kMs);
  // The first worker is building: the next frame goes to the other one, and
  // a third has nowhere to go until one reports back.
  auto second = d.Pick();
  ASSERT_TRUE(second.has_value());
  EXPECT_NE(*second, *first);
  d.OnSent(*second, 2 * kMs);
  EXPECT_FALSE(d.Pick().has_value());
  // The second finishes first: it gets the next frame (not round-robin's first).
  d.OnReport(*second, {1, 1}, 30 * kMs);
  EXPECT_EQ(d.Pick(), second);
}

TEST(WorkerDispatch, ReportThatCrossedAViewSetStillCountsIt) {
  WorkerDispatch d;
  d.OnReport("a", {5, 1}, 0);
  d.OnSent("a", 1 * kMs);  // the 6th ViewSet is on its way
  // An idle heartbeat sent before the ViewSet arrived says 5 finished.
  d.OnReport("a", {5, 1}, 2 * kMs);
  EXPECT_EQ(d.InFlight("a"), 1u);
  EXPECT_FALSE(d.Pick().has_value());
  d.OnReport("a", {6, 1}, 40 * kMs);
  EXPECT_EQ(d.InFlight("a"), 0u);
  EXPECT_EQ(d.Pick(), std::optional<std::string>("a"));
}

TEST(WorkerDispatch, FewestInFlightWinsThenLongestWithoutWork) {
  WorkerDispatch d;
  d.OnReport("a", {0, 3}, 0);
  d.OnReport("b", {0, 3}, 0);
  d.OnSent("a", 1 * kMs);
  d.OnSent("a", 2 * kMs);
  d.OnSent("b", 3 * kMs);
  EXPECT_EQ(d.Pick(), std::optional<std::string>("b"));  // 1 in flight < 2
  d.OnSent("b", 4 * kMs);
  // Both 2 in flight: "a" got its last one longer ago.
  EXPECT_EQ(d.Pick(), std::optional<std::string>("a"));
  EXPECT_EQ(d.FreeSlots(), 2u);
}

TEST(WorkerDispatch, RestartedAssemblerResynchronisesOnTheFirstReport) {
  WorkerDispatch d;  // a fresh assembler; the worker has done 1000 frames for the old one
  d.OnReport("a", {1000, 1}, 0);
  EXPECT_EQ(d.InFlight("a"), 0u);
  EXPECT_EQ(d.Pick(), std::optional<std::string>("a"));
}

TEST(WorkerDispatch, SilentWorkersAreForgottenAndRemovedOnesAreGone) {
  DispatchOptions o;
  o.forget_after_ns = 100 * kMs;
  WorkerDispatch d(o);
  d.OnReport("a", {0, 1}, 0);
  d.OnReport("b", {0, 1}, 80 * kMs);
  EXPECT_EQ(d.Expire(150 * kMs), 1u);  // "a" silent for 150 ms
  EXPECT_EQ(d.workers(), 1u);
  EXPECT_EQ(d.Pick(), std::optional<std::string>("b"));
  d.Remove("b");
  EXPECT_FALSE(d.Pick().has_value());
  d.OnSent("b", 200 * kMs);  // unknown: ignored
  EXPECT_EQ(d.workers(), 0u);
}

TEST(WorkerDispatch, BoundedNumberOfWorkers) {
  DispatchOptions o;
  o.max_workers = 2;
  WorkerDispatch d(o);
  d.OnReport("a", {0, 1}, 0);
  d.OnReport("b", {0, 1}, 0);
  d.OnReport("c", {0, 1}, 1);
  EXPECT_EQ(d.workers(), 2u);
  EXPECT_EQ(d.InFlight("c"), 0u);
}

// Simulated pool: random build times, frames every 40 ms. Least-loaded never
// queues a frame while a worker is idle; it never gives a worker more than
// its capacity.
TEST(WorkerDispatch, RandomPoolNeverQueuesBehindABusyWorkerWhileAnotherIsIdle) {
  std::mt19937 rng(11);
  std::uniform_int_distribution<int64_t> build(5 * kMs, 70 * kMs);
  WorkerDispatch d;
  std::map<std::string, std::pair<uint64_t, int64_t>> state;  // id → (finished, busy until; 0 = idle)
  for (const char* id : {"w0", "w1", "w2"}) {
    state[id] = {0, 0};
    d.OnReport(id, {0, 1}, 0);
  }
  int waited_while_idle = 0, dispatched = 0;
  std::vector<int64_t> waiting;  // frame times waiting for a worker
  for (int64_t now = 0; now < 20'000 * kMs; now += kMs) {
    for (auto& [id, s] : state) {
      if (s.second != 0 && s.second <= now) {
        s.second = 0;
        ++s.first;
        d.OnReport(id, {s.first, 1}, now);
      }
    }
    if (now % (40 * kMs) == 0) waiting.push_back(now);
    while (!waiting.empty()) {
      auto w = d.Pick();
      if (!w) break;
      ASSERT_EQ(state[*w].second, 0) << "gave a frame to a busy worker";
      d.OnSent(*w, now);
      state[*w].second = now + build(rng);
      waiting.erase(waiting.begin());
      ++dispatched;
    }
    bool idle = false;
    for (auto& [id, s] : state) idle = idle || s.second == 0;
    if (!waiting.empty() && idle) ++waited_while_idle;
  }
  EXPECT_EQ(waited_while_idle, 0);
  EXPECT_GT(dispatched, 450);
}

}  // namespace
}  // namespace hullcast::recon
