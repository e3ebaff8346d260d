#include <gtest/gtest.h>

#include "core/mesh.h"
#include "recon/contours.h"
#include "recon/draco_codec.h"
#include "recon/epvh.h"
#include "tests/unit/recon/synthetic_scenes.h"

namespace hullcast::recon {
namespace {

TEST(DracoCodec, RoundTripKeepsTopologyAndPositionsWithinQuantisation) {
  std::vector<EpvhView> views;
  for (const Camera& c : testing::RingRig(8, 4.0, 20, 300, 240, 240)) {
    auto contours = ExtractContours(testing::RenderMask(testing::BlobbyFigure(), c));
    ASSERT_TRUE(contours.ok());
    views.push_back({c, contours->silhouette});
  }
  auto hull = ComputeEpvh(views);
  ASSERT_TRUE(hull.ok());
  TriangleMesh mesh = hull->mesh;
  mesh.colors.assign(mesh.num_vertices(), Rgb8{10, 200, 30});
  DracoOptions opt;
  auto bytes = EncodeDraco(mesh, opt);
  ASSERT_TRUE(bytes.ok()) << bytes.status().ToString();
  EXPECT_LT(bytes->size(), mesh.num_faces() * 12 / 2);  // far smaller than raw indices alone
  auto back = DecodeDraco(*bytes);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(back->num_faces(), mesh.num_faces());
  EXPECT_EQ(back->num_vertices(), mesh.num_vertices());
  const TopologyReport a = AnalyzeTopology(mesh), b = AnalyzeTopology(*back);
  EXPECT_EQ(a.closed, b.closed);
  EXPECT_EQ(a.manifold, b.manifold);
  EXPECT_EQ(a.euler_characteristic, b.euler_characteristic);
  EXPECT_NEAR(back->SignedVolume(), mesh.SignedVolume(), 1e-3 * mesh.SignedVolume());
  ASSERT_EQ(back->colors.size(), back->num_vertices());
  EXPECT_EQ(back->colors[0], (Rgb8{10, 200, 30}));
}

TEST(DracoCodec, RejectsGarbageAndEmptyMeshes) {
  EXPECT_FALSE(DecodeDraco("not a draco buffer").ok());
  EXPECT_FALSE(DecodeDraco("").ok());
  EXPECT_FALSE(EncodeDraco(TriangleMesh{}).ok());
  DracoOptions o;
  o.position_bits = 0;
  EXPECT_FALSE(o.Validate().ok());
}

}  // namespace
}  // namespace hullcast::recon
