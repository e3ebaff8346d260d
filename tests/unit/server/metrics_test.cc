#include "server/metrics.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <thread>

namespace hullcast::server {
namespace {

using ::testing::HasSubstr;

TEST(Metrics, CounterGaugeText) {
  MetricsRegistry r;
  r.GetCounter("hc_frames_total", "Frames.", {{"stream", "mesh"}})->Add(5);
  r.GetCounter("hc_frames_total", "Frames.", {{"stream", "mesh"}})->Add(2);  // same series
  r.GetCounter("hc_frames_total", "Frames.", {{"stream", "track"}})->Add(1);
  r.GetGauge("hc_clients", "Clients.")->Set(3);
  const std::string text = r.Render();
  EXPECT_THAT(text, HasSubstr("# HELP hc_frames_total Frames.\n# TYPE hc_frames_total counter\n"));
  EXPECT_THAT(text, HasSubstr("hc_frames_total{stream=\"mesh\"} 7\n"));
  EXPECT_THAT(text, HasSubstr("hc_frames_total{stream=\"track\"} 1\n"));
  EXPECT_THAT(text, HasSubstr("# TYPE hc_clients gauge\nhc_clients 3\n"));
}

TEST(Metrics, HistogramBucketsAreCumulative) {
  MetricsRegistry r;
  Histogram* h = r.GetHistogram("hc_latency_seconds", "Latency.", {{"stage", "recon"}}, {0.01, 0.1, 1});
  for (double v : {0.005, 0.01, 0.05, 0.5, 2.0}) h->Observe(v);
  const std::string text = r.Render();
  EXPECT_THAT(text, HasSubstr("# TYPE hc_latency_seconds histogram\n"));
  EXPECT_THAT(text, HasSubstr("hc_latency_seconds_bucket{stage=\"recon\",le=\"0.01\"} 2\n"));  // le is inclusive
  EXPECT_THAT(text, HasSubstr("hc_latency_seconds_bucket{stage=\"recon\",le=\"0.1\"} 3\n"));
  EXPECT_THAT(text, HasSubstr("hc_latency_seconds_bucket{stage=\"recon\",le=\"1\"} 4\n"));
  EXPECT_THAT(text, HasSubstr("hc_latency_seconds_bucket{stage=\"recon\",le=\"+Inf\"} 5\n"));
  EXPECT_THAT(text, HasSubstr("hc_latency_seconds_sum{stage=\"recon\"} 2.565\n"));
  EXPECT_THAT(text, HasSubstr("hc_latency_seconds_count{stage=\"recon\"} 5\n"));
}

TEST(Metrics, LabelEscapingAndCallbacks) {
  MetricsRegistry r;
  int calls = 0;
  r.AddCallbackGauge("hc_fps", "Fps.", {{"source", "a\"b\\c\nd"}}, [&] { return ++calls * 12.5; });
  EXPECT_THAT(r.Render(), HasSubstr("hc_fps{source=\"a\\\"b\\\\c\\nd\"} 12.5\n"));
  EXPECT_THAT(r.Render(), HasSubstr("} 25\n"));
}

TEST(Metrics, TypeConflictIsAProgrammingError) {
  MetricsRegistry r;
  r.GetCounter("hc_x", "X.");
  EXPECT_THROW(r.GetGauge("hc_x", "X."), std::logic_error);
}

TEST(Metrics, ConcurrentUpdatesAreNotLost) {
  MetricsRegistry r;
  Counter* c = r.GetCounter("hc_n", "N.");
  Histogram* h = r.GetHistogram("hc_h", "H.", {}, {1.0});
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t)
    threads.emplace_back([&] {
      for (int i = 0; i < 10000; ++i) {
        c->Add();
        h->Observe(0.5);
      }
    });
  for (auto& t : threads) t.join();
  EXPECT_EQ(c->value(), 40000u);
  EXPECT_EQ(h->count(), 40000u);
  EXPECT_DOUBLE_EQ(h->sum(), 20000.0);
}

TEST(Metrics, RateMeterWindow) {
  RateMeter m(1'000'000'000);
  for (int i = 0; i < 25; ++i) m.Tick(i * 40'000'000);  // 25 fps for 1 s
  EXPECT_NEAR(m.Rate(999'000'000), 25.0, 1e-9);
  EXPECT_NEAR(m.Rate(3'000'000'000), 0.0, 1e-9);  // stream stopped: decays to 0
}

TEST(Metrics, SampleValues) {
  EXPECT_EQ(FormatSampleValue(0.1), "0.1");
  EXPECT_EQ(FormatSampleValue(1e300 * 1e300), "+Inf");
  EXPECT_EQ(FormatSampleValue(3), "3");
}

}  // namespace
}  // namespace hullcast::server
