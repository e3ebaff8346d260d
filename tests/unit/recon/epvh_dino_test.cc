// Acceptance 1 of issue 4 on real data: the exact visual hull of dino-sparse
// (16 views, some cutting the object at the border) is closed, manifold, one
// component, and reprojects onto the masks (independent rasteriser).
#include <gtest/gtest.h>

#include "core/mesh.h"
#include "recon/contours.h"
#include "recon/epvh.h"
#include "tests/unit/recon/recon_test_support.h"

namespace hullcast::recon {
namespace {

TEST(EpvhDino, ClosedManifoldOneComponentAndSilhouetteConsistent) {
  auto views = testing::LoadDinoSparse(HULLCAST_SOURCE_DIR);
  ASSERT_TRUE(views.ok()) << views.status().ToString();
  ASSERT_EQ(views->size(), 16u);
  std::vector<EpvhView> input;
  size_t contour_vertices = 0;
  for (const auto& v : *views) {
    auto c = ExtractContours(v.mask);
    ASSERT_TRUE(c.ok()) << c.status().ToString();
    contour_vertices += c->summary.vertices;
    input.push_back({v.camera, c->silhouette});
  }
  auto hull = ComputeEpvh(input);
  ASSERT_TRUE(hull.ok()) << hull.status().ToString();
  const EpvhSummary& s = hull->summary;
  std::printf("%s\n", s.ToString().c_str());
  EXPECT_EQ(s.contour_vertices, contour_vertices);
  const TopologyReport topo = AnalyzeTopology(hull->mesh);
  std::printf("%s\n", topo.ToString().c_str());
  EXPECT_TRUE(topo.closed);
  EXPECT_TRUE(topo.manifold);
  EXPECT_TRUE(topo.oriented);
  EXPECT_EQ(topo.components, 1u);
  EXPECT_TRUE(s.closed && s.manifold);
  EXPECT_GT(hull->mesh.SignedVolume(), 0.0);  // outward orientation

  double mean_iou = 0;
  for (size_t i = 0; i < views->size(); ++i) {
    const cv::Mat raster = testing::RasterizeMesh(hull->mesh, (*views)[i].camera);
    const testing::MaskScore score = testing::ScoreAgainstMask(raster, (*views)[i].mask);
    std::printf("view %2zu: IoU %.4f precision %.4f recall %.4f\n", i, score.iou, score.precision, score.recall);
    EXPECT_GE(score.precision, 0.99) << "view " << i;
    mean_iou += score.iou;
  }
  mean_iou /= double(views->size());
  std::printf("mean IoU %.4f\n", mean_iou);
  EXPECT_GE(mean_iou, 0.990);
}

}  // namespace
}  // namespace hullcast::recon
