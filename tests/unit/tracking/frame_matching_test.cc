// The per-frame baseline's id carrying (tracking/frame_matching.h).
#include "tracking/frame_matching.h"

#include <gtest/gtest.h>

namespace hullcast::tracking {
namespace {

TEST(OverlapIdMatcher, CarriesIdsByOverlapAndIssuesNewOnes) {
  OverlapIdMatcher m;
  // Six points on a line; frame 1 labels them in two halves.
  std::vector<Eigen::Vector3d> p;
  for (int i = 0; i < 6; ++i) p.emplace_back(i, 0, 0);
  const auto a = m.Match(p, {0, 0, 0, 1, 1, 1});
  EXPECT_EQ(a, (std::vector<int32_t>{0, 0, 0, 1, 1, 1}));
  // Frame 2: the points moved a little, labels renamed and the boundary
  // shifted by one: the ids follow the overlap, not the label values.
  for (auto& q : p) q.x() += 0.1;
  const auto b = m.Match(p, {5, 5, 2, 2, 2, 2});
  EXPECT_EQ(b, (std::vector<int32_t>{0, 0, 1, 1, 1, 1}));
  // Frame 3: id 1's region splits in two; the larger piece keeps id 1 (one
  // new segment per old id), the other gets a new id; the unlabelled point
  // stays -1.
  const auto c = m.Match(p, {0, 0, 9, 9, 1, -1});
  EXPECT_EQ(c[0], 0);
  EXPECT_EQ(c[2], 1);
  EXPECT_EQ(c[3], 1);
  EXPECT_EQ(c[4], 2);
  EXPECT_EQ(c[5], -1);
  EXPECT_EQ(m.ids_issued(), 3);
}

TEST(OverlapIdMatcher, OptionsValidate) {
  EXPECT_TRUE(OverlapMatchOptions{}.Validate().ok());
  OverlapMatchOptions o;
  o.min_overlap = 2.0;
  EXPECT_FALSE(o.Validate().ok());
}

}  // namespace
}  // namespace hullcast::tracking
