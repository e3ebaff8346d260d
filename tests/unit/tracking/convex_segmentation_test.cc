#include "tracking/convex_segmentation.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <random>

#include "tests/unit/tracking/test_shapes.h"
#include "tracking/segmentation_metrics.h"

namespace hullcast::tracking {
namespace {

size_t CountParts(const std::vector<int32_t>& truth) {
  return static_cast<size_t>(*std::max_element(truth.begin(), truth.end()) + 1);
}

// Every vertex in at least one segment and a valid primary segment that contains it.
void ExpectCovered(const TriangleMesh& mesh, const SegmentationResult& r) {
  ASSERT_EQ(r.primary.size(), mesh.num_vertices());
  std::vector<int> count(mesh.num_vertices(), 0);
  for (const Segment& s : r.segments) {
    for (const VertexId v : s.vertices) ++count[v.value];
  }
  for (size_t v = 0; v < mesh.num_vertices(); ++v) {
    ASSERT_GE(count[v], 1) << "vertex " << v << " in no segment";
    ASSERT_GE(r.primary[v], 0);
    ASSERT_LT(static_cast<size_t>(r.primary[v]), r.segments.size());
    const auto& vs = r.segments[r.primary[v]].vertices;
    ASSERT_TRUE(std::binary_search(vs.begin(), vs.end(), VertexId(static_cast<uint32_t>(v))));
  }
}

struct ShapeCase {
  const char* name;
  std::vector<testing::Capsule> parts;
  double cell;
  double min_rand;
  size_t slack = 1;  // allowed difference between segment and part counts
};

void RunShape(const ShapeCase& c) {
  const TriangleMesh mesh = testing::MeshCapsuleUnion(c.parts, c.cell);
  const std::vector<int32_t>& truth = mesh.int_attributes.at("part");
  auto result = SegmentConvex(mesh);
  ASSERT_TRUE(result.ok()) << result.status().ToString();
  const double rand = RandIndex(result->primary, truth);
  const PurityReport purity = SegmentPurity(result->segments, truth);
  std::printf("%s: V=%zu parts=%zu segments=%zu rand=%.3f purity=%.3f\n  %s\n", c.name, mesh.num_vertices(),
              CountParts(truth), result->segments.size(), rand, purity.weighted,
              result->summary.ToString().c_str());
  for (size_t i = 0; i < result->segments.size(); ++i) {
    const Segment& s = result->segments[i];
    std::vector<int> h(CountParts(truth), 0);
    size_t prim = 0;
    for (auto v : s.vertices) ++h[truth[v.value]];
    for (size_t v = 0; v < mesh.num_vertices(); ++v) prim += result->primary[v] == (int)i;
    std::printf("   seg %zu kind=%s depth=%d n=%zu primary=%zu extent=%.2f parts:", i, SegmentKindName(s.kind), s.depth, s.vertices.size(), prim, s.extent);
    for (size_t k = 0; k < h.size(); ++k) if (h[k]) std::printf(" %zu:%d", k, h[k]);
    std::printf("\n");
  }
  ExpectCovered(mesh, *result);
  const size_t parts = CountParts(truth);
  EXPECT_GE(result->segments.size() + c.slack, parts) << c.name;
  EXPECT_LE(result->segments.size(), parts + c.slack) << c.name;
  EXPECT_GE(rand, c.min_rand) << c.name;
  EXPECT_TRUE(result->summary.warnings.empty()) << result->summary.ToString();
}

TEST(ConvexSegmentation, StarOfThreeCapsules) { RunShape({"star3", testing::Star(3), 0.025, 0.85}); }
TEST(ConvexSegmentation, StarOfFiveCapsules) { RunShape({"star5", testing::Star(5), 0.025, 0.85}); }
TEST(ConvexSegmentation, StarOfSevenCapsules) { RunShape({"star7", testing::Star(7), 0.025, 0.85}); }
TEST(ConvexSegmentation, LShape) { RunShape({"L", testing::LShape(), 0.025, 0.75}); }
TEST(ConvexSegmentation, Dumbbell) { RunShape({"dumbbell", testing::Dumbbell(), 0.025, 0.75}); }
TEST(ConvexSegmentation, StickFigure) { RunShape({"stick", testing::StickFigure(), 0.018, 0.85, 2}); }

TEST(ConvexSegmentation, ConvexShapeIsOneSegment) {
  const TriangleMesh mesh = testing::MeshCapsuleUnion(
      {{Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0.3, 0.1, 0), 0.2, 0}}, 0.03);
  auto result = SegmentConvex(mesh);
  ASSERT_TRUE(result.ok());
  std::printf("capsule: %s\n", result->summary.ToString().c_str());
  ExpectCovered(mesh, *result);
  EXPECT_EQ(result->segments.size(), 1u);
}

}  // namespace
}  // namespace hullcast::tracking
