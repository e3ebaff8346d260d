#include <gtest/gtest.h>

#include "recon/contours.h"
#include "recon/epvh.h"
#include "recon/finishing.h"
#include "tests/unit/recon/synthetic_scenes.h"

namespace hullcast::recon {
namespace {

// Two spheres of different colours, one hiding parts of the other in several
// views: the median colour over the cameras that see a vertex (occlusion by
// ray casting) is its sphere's colour.
TEST(Finishing, MedianColourOverVisibleCameras) {
  testing::Solid a, b;
  a.centre = {-0.35, 0, 0};
  a.radii = Eigen::Vector3d::Constant(0.3);
  b.centre = {0.35, 0, 0};
  b.radii = Eigen::Vector3d::Constant(0.3);
  const testing::Shape shape{a, b};
  const std::vector<cv::Vec3b> colours{{200, 30, 30}, {30, 200, 30}};
  std::vector<Camera> cams = testing::RingRig(8, 3.0, 25, 300, 240, 240);
  std::vector<EpvhView> views;
  std::vector<cv::Mat> images;
  for (const Camera& c : cams) {
    auto contours = ExtractContours(testing::RenderMask(shape, c));
    ASSERT_TRUE(contours.ok());
    views.push_back({c, contours->silhouette});
    images.push_back(testing::RenderColour(shape, colours, c));
  }
  auto hull = ComputeEpvh(views);
  ASSERT_TRUE(hull.ok());
  TriangleMesh mesh = hull->mesh;
  auto s = ColourVertices(mesh, cams, images);
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  ASSERT_EQ(mesh.colors.size(), mesh.num_vertices());
  EXPECT_GT(s->occluded, 0u);
  EXPECT_GE(s->coloured, mesh.num_vertices() * 95 / 100);
  size_t right = 0;
  for (size_t v = 0; v < mesh.num_vertices(); ++v) {
    const auto& want = mesh.positions[v].x() < 0 ? colours[0] : colours[1];
    const Rgb8& got = mesh.colors[v];
    right += std::abs(got[0] - want[0]) < 40 && std::abs(got[1] - want[1]) < 40;
  }
  EXPECT_GE(double(right) / mesh.num_vertices(), 0.95);
  // Without occlusion handling the hidden sides would take the other colour:
  // check that some vertices were really decided by visibility.
  ColourOptions all_facing;
  all_facing.cos_min = -1;
  TriangleMesh m2 = hull->mesh;
  auto s2 = ColourVertices(m2, cams, images, all_facing);
  ASSERT_TRUE(s2.ok());
  EXPECT_GT(s2->occluded, s->occluded);
}

TEST(Finishing, RejectsMismatchedInputs) {
  TriangleMesh m;
  std::vector<Camera> cams(1);
  cams[0].width = 10;
  cams[0].height = 10;
  EXPECT_FALSE(ColourVertices(m, cams, {}).ok());
  EXPECT_FALSE(ColourVertices(m, cams, {cv::Mat(5, 5, CV_8UC3)}).ok());
  ColourOptions o;
  o.offset_ratio = -1;
  EXPECT_FALSE(o.Validate().ok());
}

}  // namespace
}  // namespace hullcast::recon
