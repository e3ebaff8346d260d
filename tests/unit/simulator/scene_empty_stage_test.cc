// The empty stage before the performance (SimOptions::empty_frames): what a
// capture room records to learn its background. Masks are empty, and frame
// `empty_frames` is the motion's instant 0.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "simulator/studio.h"

namespace hullcast::sim {
namespace {

SimOptions Small() {
  SimOptions o;
  o.motion = "handshake";
  o.num_cameras = 3;
  o.width = 160;
  o.height = 120;
  return o;
}

TEST(SceneEmptyStage, MasksAreEmptyThenThePerformanceStarts) {
  SimOptions with = Small();
  with.empty_frames = 4;
  auto a = Studio::Create(with);
  auto b = Studio::Create(Small());
  ASSERT_TRUE(a.ok() && b.ok());
  for (int cam = 0; cam < 3; ++cam) {
    RenderedView empty, start, reference;
    ASSERT_TRUE((*a)->RenderView(2, cam, &empty).ok());
    EXPECT_EQ(cv::countNonZero(empty.mask), 0) << "camera " << cam << " sees an actor on the empty stage";
    ASSERT_TRUE((*a)->RenderView(4, cam, &start).ok());
    ASSERT_TRUE((*b)->RenderView(0, cam, &reference).ok());
    EXPECT_GT(cv::countNonZero(start.mask), 0);
    EXPECT_EQ(cv::countNonZero(start.mask != reference.mask), 0) << "frame 4 is not the motion's instant 0";
  }
  SimOptions bad = Small();
  bad.empty_frames = -1;
  EXPECT_FALSE(bad.Validate().ok());
}

}  // namespace
}  // namespace hullcast::sim
