// Segmentation of real EPVH hulls of the simulator's actors: the hull of each
// frame's rendered masks (recon), segmented (§2), evaluated against the
// simulator's `part` labels (each hull vertex takes the part of the nearest
// truth vertex, issue 7's evaluation rule).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/integration/tracking_eval/sim_hulls.h"
#include "tracking/convex_segmentation.h"
#include "tracking/segmentation_metrics.h"

namespace hullcast::tracking {
namespace {

TEST(EpvhHulls, DanceFramesSegmentIntoParts) {
  sim::SimOptions o;
  o.motion = "dance";
  auto studio = sim::Studio::Create(o);
  ASSERT_TRUE(studio.ok()) << studio.status().ToString();
  double rand_sum = 0.0;
  int frames = 0;
  for (int64_t index : {0, 40, 80}) {
    auto made = eval::MakeSimHull(**studio, index);
    ASSERT_TRUE(made.ok()) << made.status().ToString();
    const eval::SimHull& f = *made;
    ASSERT_GT(f.hull.num_vertices(), 100u);
    auto r = SegmentConvex(f.hull);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    const double rand = RandIndex(r->primary, f.labels);
    const PurityReport purity = SegmentPurity(r->segments, f.labels);
    std::printf("dance frame %ld: hull V=%zu segments=%zu rand=%.3f purity=%.3f\n  %s\n", static_cast<long>(index),
                f.hull.num_vertices(), r->segments.size(), rand, purity.weighted, r->summary.ToString().c_str());
    // Every vertex covered; a body is more than one convex piece.
    for (int32_t p : r->primary) ASSERT_GE(p, 0);
    EXPECT_GE(r->segments.size(), 5u);
    EXPECT_GE(rand, 0.8);
    rand_sum += rand;
    ++frames;
  }
  std::printf("mean rand index over %d EPVH hulls: %.3f\n", frames, rand_sum / frames);
}

}  // namespace
}  // namespace hullcast::tracking
