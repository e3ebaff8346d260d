#include "simulator/fault.h"

#include <cmath>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "simulator/studio.h"

namespace hullcast::sim {
namespace {

using ::testing::HasSubstr;

Result<FaultOptions> Parse(const std::string& yaml) {
  return FaultOptions::FromYaml(YAML::Load(yaml), "studio.yaml");
}

TEST(FaultOptions, AbsentSectionMeansNoFaults) {
  auto f = Parse("motion: walk\n");
  ASSERT_TRUE(f.ok());
  EXPECT_FALSE(f->any());
  EXPECT_TRUE(FaultOptions::FromYaml(YAML::Node(), "x").ok());
}

TEST(FaultOptions, ParsesEveryKey) {
  auto f = Parse(R"(
faults:
  seed: 7
  drop_rate: 0.25
  timestamp_jitter_us: 150
  flicker: 0.1
  shadow_strength: 0.9
  outages:
    - {camera: 3, at_s: 4.0, duration_s: 1.5, mode: power_cycle}
    - {camera: 1, at_s: 0.5, duration_s: 2}
)");
  ASSERT_TRUE(f.ok()) << f.status().ToString();
  EXPECT_EQ(f->seed, 7u);
  EXPECT_DOUBLE_EQ(f->drop_rate, 0.25);
  EXPECT_DOUBLE_EQ(f->timestamp_jitter_us, 150);
  ASSERT_EQ(f->outages.size(), 2u);
  EXPECT_EQ(f->outages[0].camera, 1);  // sorted by start
  EXPECT_EQ(f->outages[0].mode, OutageMode::kLink);
  EXPECT_EQ(f->outages[1].mode, OutageMode::kPowerCycle);
  EXPECT_DOUBLE_EQ(f->outages[1].duration_s, 1.5);
  SimOptions sim;
  ApplyRendererFaults(*f, &sim);
  EXPECT_DOUBLE_EQ(sim.flicker, 0.1);
  EXPECT_DOUBLE_EQ(sim.shadow_strength, 0.9);
  EXPECT_TRUE(f->Validate(4).ok());
  EXPECT_THAT(f->Validate(2).message(), HasSubstr("camera: 3"));
}

TEST(FaultOptions, ErrorsNameTheKey) {
  EXPECT_THAT(Parse("faults: {drop_rte: 0.1}").status().message(), HasSubstr("unknown key 'drop_rte'"));
  EXPECT_THAT(Parse("faults: {drop_rate: 1.5}").status().message(), HasSubstr("drop_rate"));
  EXPECT_THAT(Parse("faults: {drop_rate: lots}").status().message(), HasSubstr("sim.faults.drop_rate"));
  EXPECT_THAT(Parse("faults: {outages: [{camera: 0, mode: unplug}]}").status().message(), HasSubstr("mode"));
  EXPECT_THAT(Parse("faults: {outages: [{camera: 0, duration_s: 0}]}").status().message(), HasSubstr("duration_s"));
  EXPECT_THAT(Parse("faults: {outages: [{camera: 0, at_s: 1, duration_s: 2}, {camera: 0, at_s: 2, duration_s: 1}]}")
                  .status().message(), HasSubstr("overlapping"));
  EXPECT_THAT(Parse("faults: [1, 2]").status().message(), HasSubstr("expected a map"));
  EXPECT_THAT(Parse("faults: {timestamp_jitter_us: -1}").status().message(), HasSubstr("timestamp_jitter_us"));
}

TEST(FaultPlan, DropsAreSeededAndHitTheRate) {
  FaultOptions o;
  o.drop_rate = 0.1;
  o.seed = 42;
  FaultPlan a(o), b(o);
  o.seed = 43;
  FaultPlan c(o);
  int drops = 0, differ = 0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const bool d = a.DropsFrame(i % 8, i / 8);
    EXPECT_EQ(d, b.DropsFrame(i % 8, i / 8));
    drops += d;
    differ += d != c.DropsFrame(i % 8, i / 8);
  }
  // Binomial(20000, 0.1): sigma = 42, so ±300 is > 7 sigma.
  EXPECT_NEAR(drops, n / 10, 300);
  EXPECT_GT(differ, 1000);  // another seed, other frames
  EXPECT_FALSE(FaultPlan().DropsFrame(0, 0));
  o.drop_rate = 1.0;
  EXPECT_TRUE(FaultPlan(o).DropsFrame(3, 99));
}

TEST(FaultPlan, JitterIsGaussianWithTheGivenSigma) {
  FaultOptions o;
  o.timestamp_jitter_us = 100;
  FaultPlan plan(o);
  double sum = 0, sum2 = 0;
  const int n = 20000;
  int64_t max_abs = 0;
  for (int i = 0; i < n; ++i) {
    const double j = plan.TimestampJitterNs(i % 4, i) * 1e-3;  // µs
    sum += j;
    sum2 += j * j;
    max_abs = std::max<int64_t>(max_abs, std::llabs(plan.TimestampJitterNs(i % 4, i)));
  }
  const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 0.0, 3.0);  // sigma of the mean = 0.7 µs
  EXPECT_NEAR(sd, 100.0, 3.0);
  EXPECT_LE(max_abs, 400000);  // clamped at 4 sigma
  EXPECT_EQ(FaultPlan().TimestampJitterNs(0, 5), 0);
}

TEST(FaultPlan, OutagesOfOneCamera) {
  FaultOptions o;
  o.outages = {{2, 1.0, 1.0, OutageMode::kLink}, {0, 2.0, 1.0, OutageMode::kLink}, {2, 5.0, 1.0, OutageMode::kPowerCycle}};
  FaultPlan plan(o);
  ASSERT_EQ(plan.OutagesOf(2).size(), 2u);
  EXPECT_EQ(plan.OutagesOf(2)[1].mode, OutageMode::kPowerCycle);
  EXPECT_TRUE(plan.OutagesOf(1).empty());
}

}  // namespace
}  // namespace hullcast::sim
