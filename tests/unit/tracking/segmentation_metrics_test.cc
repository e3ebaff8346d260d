#include "tracking/segmentation_metrics.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace hullcast::tracking {
namespace {

TEST(RandIndex, IdenticalUpToRenamingIsOne) {
  EXPECT_DOUBLE_EQ(RandIndex({0, 0, 1, 1, 2}, {5, 5, 3, 3, 9}), 1.0);
}

TEST(RandIndex, MatchesAHandCount) {
  // Pairs of {a,b,c,d}: labels {0,0,1,1}, truth {0,1,1,1}.
  // ab: same/diff ✗, ac: diff/diff ✓, ad ✓, bc: diff/same ✗, bd ✗, cd: same/same ✓ → 3/6.
  EXPECT_DOUBLE_EQ(RandIndex({0, 0, 1, 1}, {0, 1, 1, 1}), 0.5);
  // All in one segment against all different: every pair disagrees.
  EXPECT_DOUBLE_EQ(RandIndex({0, 0, 0}, {0, 1, 2}), 0.0);
}

TEST(RandIndex, IgnoresUnlabelledVertices) {
  EXPECT_DOUBLE_EQ(RandIndex({0, 0, -1, 1}, {1, 1, 0, 2}), 1.0);
  EXPECT_DOUBLE_EQ(RandIndex({0}, {0}), 1.0);
}

TEST(SegmentPurity, PerSegmentAndWeighted) {
  std::vector<Segment> segments(2);
  for (uint32_t v : {0u, 1u, 2u, 3u}) segments[0].vertices.push_back(VertexId(v));
  for (uint32_t v : {3u, 4u}) segments[1].vertices.push_back(VertexId(v));
  const PurityReport p = SegmentPurity(segments, {7, 7, 7, 8, 8});
  ASSERT_EQ(p.per_segment.size(), 2u);
  EXPECT_DOUBLE_EQ(p.per_segment[0], 0.75);
  EXPECT_DOUBLE_EQ(p.per_segment[1], 1.0);
  EXPECT_DOUBLE_EQ(p.mean, 0.875);
  EXPECT_DOUBLE_EQ(p.weighted, (3.0 + 2.0) / 6.0);
}

TEST(TransferLabels, NearestTruthVertex) {
  const std::vector<Eigen::Vector3d> truth = {{0, 0, 0}, {1, 0, 0}, {0, 5, 0}};
  const std::vector<int32_t> labels = {1, 2, 3};
  const auto out = TransferLabels(truth, labels, {{0.1, 0, 0}, {0.9, 0.2, 0}, {0, 4, 0}});
  EXPECT_THAT(out, ::testing::ElementsAre(1, 2, 3));
  EXPECT_THAT(TransferLabels({}, {}, {{0, 0, 0}}), ::testing::ElementsAre(-1));
}

TEST(Coherence, CountsFramesWhereAnIdMapsToItsUsualPart) {
  CoherenceAccumulator c;
  // Id 7 covers part 1 in three frames and part 2 in one; id 8 always part 3.
  c.AddFrame({7, 7, 8}, {1, 1, 3});
  c.AddFrame({7, 7, 8}, {1, 2, 3});  // tie 1/2: the lower part (1) is the majority
  c.AddFrame({7, 7, 8}, {2, 2, 3});
  c.AddFrame({7, 7, 8, -1}, {1, 1, 3, 1});
  EXPECT_EQ(c.segments(), 2u);
  EXPECT_EQ(c.appearances(), 8u);
  EXPECT_DOUBLE_EQ(c.coherence(), 7.0 / 8.0);
  // Weighted by vertices: id 7 has 2 vertices per frame, id 8 one.
  EXPECT_DOUBLE_EQ(c.vertex_weighted(), (6.0 + 4.0) / 12.0);
  EXPECT_NE(c.Report().find("id 7: part 1 x3 part 2 x1"), std::string::npos);
}

}  // namespace
}  // namespace hullcast::tracking
