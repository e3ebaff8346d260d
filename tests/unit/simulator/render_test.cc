// Renderer tests: masks against an independent rasteriser, determinism, the
// mask-only and single-ray paths, noise, shadows, flicker, distortion, layouts.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "simulator/render.h"
#include "simulator/scene.h"
#include "simulator/studio.h"
#include "tests/unit/simulator/scene_raster.h"

namespace hullcast::sim {
namespace {

using testing::MaskIoU;
using testing::RasteriseSilhouette;
using testing::RasteriseWithMatrix;

std::unique_ptr<Studio> Make(SimOptions o) {
  auto s = Studio::Create(o);
  EXPECT_TRUE(s.ok()) << s.status().ToString();
  return std::move(s).value();
}

TEST(RenderTest, MasksMatchIndependentRasteriser) {
  for (const std::string motion : {"walk", "handshake", "juggle"}) {
    SimOptions o;
    o.motion = motion;
    auto studio = Make(o);
    for (int64_t frame : {0, 17, 41}) {
      auto f = studio->Render(frame);
      ASSERT_TRUE(f.ok());
      for (int c = 0; c < studio->num_cameras(); ++c) {
        const Camera& cam = studio->cameras()[c];
        const cv::Mat ref = RasteriseWithMatrix(f->truth, cam.ProjectionMatrix(), cam.width, cam.height);
        const double iou = MaskIoU(ref, f->views[c].mask);
        EXPECT_GE(iou, 0.995) << motion << " frame " << frame << " camera " << c;
        EXPECT_GT(cv::countNonZero(f->views[c].mask), 1000) << motion << " camera " << c;
      }
    }
  }
}

TEST(RenderTest, DistortedMasksMatchRasteriserThroughTheLens) {
  SimOptions o;
  o.distortion = true;
  o.num_cameras = 4;
  auto studio = Make(o);
  auto f = studio->Render(20);
  ASSERT_TRUE(f.ok());
  for (int c = 0; c < studio->num_cameras(); ++c) {
    const Camera& cam = studio->cameras()[c];
    ASSERT_FALSE(cam.distortion.IsZero());
    const cv::Mat ref = RasteriseSilhouette(f->truth, cam.width, cam.height,
                                            [&](const Eigen::Vector3d& x) { return cam.Project(x); });
    // Straight triangle edges stand in for slightly curved ones: a looser bound.
    const double lens_iou = MaskIoU(ref, f->views[c].mask);
    EXPECT_GE(lens_iou, 0.99) << "camera " << c;
    // The lens is really applied: the pinhole projection agrees less.
    const cv::Mat pinhole = RasteriseWithMatrix(f->truth, cam.ProjectionMatrix(), cam.width, cam.height);
    EXPECT_GT(lens_iou, MaskIoU(pinhole, f->views[c].mask) + 0.001) << "camera " << c;
  }
}

TEST(RenderTest, SameSeedSameImagesOtherSeedOtherImages) {
  SimOptions o;
  o.num_cameras = 3;
  auto a = Make(o), b = Make(o);
  o.seed = 2;
  auto c = Make(o);
  auto fa = a->Render(7), fb = b->Render(7), fc = c->Render(7);
  ASSERT_TRUE(fa.ok() && fb.ok() && fc.ok());
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(cv::norm(fa->views[i].rgb, fb->views[i].rgb, cv::NORM_INF), 0);
    EXPECT_EQ(cv::norm(fa->views[i].mask, fb->views[i].mask, cv::NORM_INF), 0);
    EXPECT_GT(cv::norm(fa->views[i].rgb, fc->views[i].rgb, cv::NORM_L1), 0);
  }
  EXPECT_EQ(fa->truth.positions, fb->truth.positions);
}

TEST(RenderTest, RenderViewAndMaskAgreeWithRender) {
  SimOptions o;
  o.num_cameras = 4;
  o.motion = "dance";
  auto s = Make(o);
  auto f = s->Render(33);
  ASSERT_TRUE(f.ok());
  for (int c = 0; c < 4; ++c) {
    RenderedView v;
    ASSERT_TRUE(s->RenderView(33, c, &v).ok());
    EXPECT_EQ(cv::norm(v.rgb, f->views[c].rgb, cv::NORM_INF), 0);
    cv::Mat m;
    ASSERT_TRUE(s->RenderMask(33, c, &m).ok());
    EXPECT_EQ(cv::norm(m, f->views[c].mask, cv::NORM_INF), 0);
  }
  RenderedView v;
  EXPECT_FALSE(s->RenderView(33, 4, &v).ok());
  EXPECT_FALSE(s->RenderView(-1, 0, &v).ok());
}

TEST(RenderTest, PacketPathMatchesSingleRayBaseline) {
  SimOptions o;
  o.num_cameras = 2;
  o.noise_sigma = 0;
  auto scene = Scene::Create(o);
  ASSERT_TRUE(scene.ok());
  auto studio = Make(o);
  Renderer r(**scene, studio->cameras(), o);
  auto frame = r.Build(5, (*scene)->Pose(0.2));
  for (int c = 0; c < 2; ++c) {
    RenderedView fast, slow;
    r.RenderView(*frame, c, true, &fast);
    r.RenderViewSingleRay(*frame, c, &slow);
    EXPECT_EQ(cv::norm(fast.mask, slow.mask, cv::NORM_L1), 0);
    EXPECT_LE(cv::norm(fast.rgb, slow.rgb, cv::NORM_INF), 1);
  }
}

// The culling of primary rays (per-part screen rectangles), of stage shadow
// rays (light-space cells of the part boxes) and the direct path of stage-only
// tiles must not change the image: every camera of a two-actor room, at
// instants where the actors' shadows fall on the floor and the backdrop, against
// the single-ray baseline that casts every primary and shadow ray. The serial
// path (the GigE Vision server's render threads) gives the same bytes as the
// parallel one.
TEST(RenderTest, CulledRaysKeepTheImageOfEveryCamera) {
  SimOptions o;
  o.motion = "handshake";
  o.seed = 7;
  o.width = 160;
  o.height = 120;
  o.noise_sigma = 0;
  auto scene = Scene::Create(o);
  ASSERT_TRUE(scene.ok());
  auto studio = Make(o);
  Renderer r(**scene, studio->cameras(), o);
  SimOptions no_shadow = o;
  no_shadow.shadow_strength = 0;
  Renderer plain(**scene, studio->cameras(), no_shadow);
  int shadowed_views = 0;
  for (const double t : {0.0, 1.6, 3.1}) {
    auto frame = r.Build(static_cast<int64_t>(t * o.frame_rate), (*scene)->Pose(t));
    for (int c = 0; c < studio->num_cameras(); ++c) {
      RenderedView fast, serial, slow, unshadowed;
      r.RenderView(*frame, c, true, &fast);
      r.RenderView(*frame, c, true, &serial, /*parallel=*/false);
      r.RenderViewSingleRay(*frame, c, &slow);
      EXPECT_EQ(cv::norm(fast.mask, slow.mask, cv::NORM_L1), 0) << "camera " << c << " t " << t;
      EXPECT_LE(cv::norm(fast.rgb, slow.rgb, cv::NORM_INF), 1) << "camera " << c << " t " << t;
      EXPECT_EQ(cv::norm(fast.rgb, serial.rgb, cv::NORM_INF), 0);
      EXPECT_EQ(cv::norm(fast.mask, serial.mask, cv::NORM_INF), 0);
      // The test is only worth something where shadows are in the picture:
      // stage pixels darker than the lit stage by the shadow's share.
      plain.RenderView(*frame, c, true, &unshadowed);
      cv::Mat diff;
      cv::absdiff(fast.rgb, unshadowed.rgb, diff);
      const cv::Mat dark = diff.reshape(1) > 20;
      shadowed_views += cv::countNonZero(dark) > 50 ? 1 : 0;
    }
  }
  EXPECT_GE(shadowed_views, 6);
}

TEST(RenderTest, NoiseShadowsAndFlicker) {
  SimOptions o;
  o.num_cameras = 1;
  o.noise_sigma = 0;
  auto clean = Make(o)->Render(3);
  o.noise_sigma = 4;
  auto noisy = Make(o)->Render(3);
  cv::Mat diff;
  cv::Mat a, b;
  clean->views[0].rgb.convertTo(a, CV_32F);
  noisy->views[0].rgb.convertTo(b, CV_32F);
  cv::Scalar mean, sd;
  cv::meanStdDev(b - a, mean, sd);
  EXPECT_NEAR(sd[1], 4.0, 0.5);
  EXPECT_NEAR(mean[1], 0.0, 0.2);

  // Shadows: the stage gets darker where the key light is blocked.
  o.noise_sigma = 0;
  o.shadow_strength = 0;
  auto flat = Make(o)->Render(3);
  o.shadow_strength = 1;
  auto shadowed = Make(o)->Render(3);
  cv::Mat lighter = flat->views[0].rgb > shadowed->views[0].rgb + 20;
  std::vector<cv::Mat> ch;
  cv::split(lighter, ch);
  EXPECT_GT(cv::countNonZero(ch[1]), 300);  // a real shadow area, in green
  EXPECT_GT(cv::countNonZero(ch[1] & ~flat->views[0].mask), 300);  // cast on the stage, not only self-shadowing

  // Flicker changes the light from frame to frame; without it the empty stage is steady.
  o.shadow_strength = 0.6;
  o.flicker = 0.2;
  auto flick = Make(o);
  std::vector<double> means;
  for (int i = 0; i < 6; ++i) means.push_back(cv::mean(flick->Render(i)->views[0].rgb)[1]);
  EXPECT_GT(*std::max_element(means.begin(), means.end()) - *std::min_element(means.begin(), means.end()), 5.0);
}

TEST(RenderTest, DomeAndLargeRigsSeeTheWholeActor) {
  SimOptions o;
  o.layout = "dome";
  o.num_cameras = 12;
  o.motion = "spin";
  auto s = Make(o);
  auto f = s->Render(9);
  ASSERT_TRUE(f.ok());
  for (int c = 0; c < 12; ++c) {
    const cv::Mat& m = f->views[c].mask;
    EXPECT_GT(cv::countNonZero(m), 500) << c;
    // Not cut by the image border.
    EXPECT_EQ(cv::countNonZero(m.row(0)) + cv::countNonZero(m.row(m.rows - 1)) + cv::countNonZero(m.col(0)) +
                  cv::countNonZero(m.col(m.cols - 1)), 0) << c;
  }
  o.layout = "ring";
  o.num_cameras = 64;
  o.width = 1920;
  o.height = 1080;
  auto big = Make(o);
  EXPECT_EQ(big->num_cameras(), 64);
  EXPECT_EQ(big->camera_ids().back(), "cam63");
  RenderedView v;
  ASSERT_TRUE(big->RenderView(2, 63, &v).ok());
  EXPECT_EQ(v.rgb.cols, 1920);
  EXPECT_EQ(v.rgb.rows, 1080);
  EXPECT_GT(cv::countNonZero(v.mask), 5000);
}

}  // namespace
}  // namespace hullcast::sim
