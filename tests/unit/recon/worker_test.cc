// Worker without sockets: dino-sparse silhouettes as a ViewSet → MeshFrame
// (geometry, stats, stage times), partial sets, skipped views, bad input.
#include "recon/worker.h"

#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/mesh.h"
#include "proto/convert.h"
#include "recon/contours.h"
#include "tests/unit/recon/recon_test_support.h"

namespace hullcast::recon {
namespace {

std::string CamId(size_t i) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "cam%02zu", i);
  return buf;
}

class WorkerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto views = testing::LoadDinoSparse(HULLCAST_SOURCE_DIR);
    ASSERT_TRUE(views.ok()) << views.status().ToString();
    calibration_ = new std::vector<CameraCalibration>();
    frames_ = new std::vector<v1::SilhouetteFrame>();
    for (size_t i = 0; i < views->size(); ++i) {
      const auto& v = (*views)[i];
      calibration_->push_back({CamId(i), v.camera});
      auto contours = ExtractContours(v.mask);
      ASSERT_TRUE(contours.ok()) << contours.status().ToString();
      v1::SilhouetteFrame f;
      f.set_schema_version(proto::kSchemaVersion);
      f.set_camera_id(CamId(i));
      f.set_camera_index(static_cast<uint32_t>(i));
      f.set_frame_id(7);
      f.set_width(static_cast<uint32_t>(v.camera.width));
      f.set_height(static_cast<uint32_t>(v.camera.height));
      f.set_receive_wall_ns(1000 + static_cast<int64_t>(i));
      f.set_publish_wall_ns(2000 + static_cast<int64_t>(i));
      proto::SilhouetteToProto(contours->silhouette, &f);
      frames_->push_back(std::move(f));
    }
  }
  static void TearDownTestSuite() {
    delete calibration_;
    delete frames_;
  }

  static v1::ViewSet Set(const std::vector<size_t>& missing = {}) {
    v1::ViewSet s;
    s.set_schema_version(proto::kSchemaVersion);
    s.set_frame_id(7);
    s.set_assembled_wall_ns(3000);
    for (size_t i = 0; i < frames_->size(); ++i) {
      s.add_expected_camera_ids(CamId(i));
      if (std::find(missing.begin(), missing.end(), i) != missing.end()) {
        s.add_missing_camera_ids(CamId(i));
      } else {
        *s.add_views() = (*frames_)[i];
      }
    }
    s.set_partial(!missing.empty());
    return s;
  }

  static std::vector<CameraCalibration>* calibration_;
  static std::vector<v1::SilhouetteFrame>* frames_;
};
std::vector<CameraCalibration>* WorkerTest::calibration_ = nullptr;
std::vector<v1::SilhouetteFrame>* WorkerTest::frames_ = nullptr;

TEST_F(WorkerTest, CreateValidatesTheCalibration) {
  EXPECT_FALSE(Worker::Create({}, {}).ok());
  auto cams = *calibration_;
  cams[1].id = cams[0].id;
  EXPECT_FALSE(Worker::Create(cams, {}).ok());
  cams = *calibration_;
  cams[2].camera.width = 0;
  EXPECT_FALSE(Worker::Create(cams, {}).ok());
  WorkerOptions o;
  o.min_views = 1;
  EXPECT_FALSE(Worker::Create(*calibration_, o).ok());
}

TEST_F(WorkerTest, FullSetGivesClosedManifoldMeshWithStatsAndTimes) {
  auto worker = Worker::Create(*calibration_, {});
  ASSERT_TRUE(worker.ok()) << worker.status().ToString();
  const v1::ViewSet set = Set();
  auto mesh = worker->ProcessMessage(set.SerializeAsString());
  ASSERT_TRUE(mesh.ok()) << mesh.status().ToString();
  EXPECT_TRUE(proto::Validate(*mesh).ok());
  EXPECT_EQ(mesh->frame_id(), 7u);
  const auto& st = mesh->stats();
  EXPECT_TRUE(st.closed());
  EXPECT_TRUE(st.manifold());
  EXPECT_FALSE(st.partial());
  EXPECT_EQ(st.camera_count(), 16u);
  EXPECT_EQ(st.components(), 1u);
  EXPECT_GT(st.contour_vertices(), 1000u);
  EXPECT_GT(st.recon_ms(), 0.0);
  EXPECT_EQ(mesh->camera_ids_size(), 16);
  // The geometry decodes and is what the stats claim.
  auto decoded = proto::MeshFromProto(*mesh);
  ASSERT_TRUE(decoded.ok()) << decoded.status().ToString();
  const TopologyReport topo = AnalyzeTopology(*decoded);
  EXPECT_TRUE(topo.closed);
  EXPECT_TRUE(topo.manifold);
  EXPECT_GT(decoded->num_faces(), 100u);
  // Stage times: trigger = earliest receive, capture = latest publish.
  const auto& t = mesh->times();
  EXPECT_EQ(t.trigger_wall_ns(), 1000);
  EXPECT_EQ(t.capture_wall_ns(), 2015);
  EXPECT_EQ(t.assembled_wall_ns(), 3000);
  EXPECT_GT(t.recon_start_wall_ns(), 0);
  EXPECT_GE(t.recon_end_wall_ns(), t.recon_start_wall_ns());
  EXPECT_EQ(t.published_wall_ns(), 0);  // the sequencer's
  ASSERT_EQ(t.extra_size(), 5);
  for (const auto& e : t.extra()) {
    EXPECT_GE(e.wall_ns(), t.recon_start_wall_ns());
    EXPECT_LE(e.wall_ns(), t.recon_end_wall_ns() + 1'000'000);
  }
  EXPECT_EQ(worker->summary().built, 1u);
  EXPECT_EQ(worker->summary().errors, 0u);
}

TEST_F(WorkerTest, MissingViewGivesPartialMeshFromTheOthers) {
  auto worker = Worker::Create(*calibration_, {});
  ASSERT_TRUE(worker.ok());
  auto mesh = worker->Process(Set({3}));
  ASSERT_TRUE(mesh.ok()) << mesh.status().ToString();
  EXPECT_TRUE(mesh->stats().partial());
  EXPECT_EQ(mesh->stats().camera_count(), 15u);
  EXPECT_TRUE(mesh->stats().closed());
  EXPECT_TRUE(mesh->stats().manifold());
  EXPECT_THAT(std::vector<std::string>(mesh->camera_ids().begin(), mesh->camera_ids().end()),
              ::testing::Not(::testing::Contains("cam03")));
  EXPECT_EQ(worker->summary().partial, 1u);
}

TEST_F(WorkerTest, UnusableViewsAreSkippedAndCounted) {
  // cam05 not calibrated; cam06 with another image size; cam07 still learning.
  auto cams = *calibration_;
  cams.erase(cams.begin() + 5);
  auto worker = Worker::Create(cams, {});
  ASSERT_TRUE(worker.ok());
  v1::ViewSet set = Set();
  set.mutable_views(6)->set_width(set.views(6).width() + 10);
  set.mutable_views(7)->set_background_learning(true);
  auto mesh = worker->Process(set);
  ASSERT_TRUE(mesh.ok()) << mesh.status().ToString();
  EXPECT_EQ(mesh->stats().camera_count(), 13u);
  EXPECT_TRUE(mesh->stats().partial());
  EXPECT_EQ(worker->summary().skipped_views, 3u);
}

TEST_F(WorkerTest, BadInputIsAnErrorAndTheWorkerGoesOn) {
  auto worker = Worker::Create(*calibration_, {});
  ASSERT_TRUE(worker.ok());
  EXPECT_FALSE(worker->ProcessMessage(std::string("\x1a\xff\xff\xff\xff\x0f", 6)).ok());
  v1::ViewSet inconsistent = Set({2});
  inconsistent.set_partial(false);  // missing cameras but not partial: invalid
  EXPECT_FALSE(worker->Process(inconsistent).ok());
  v1::ViewSet one;
  one.set_schema_version(proto::kSchemaVersion);
  one.set_frame_id(7);
  *one.add_views() = (*frames_)[0];
  EXPECT_FALSE(worker->Process(one).ok());  // one view: below min_views
  EXPECT_EQ(worker->summary().errors, 3u);
  EXPECT_TRUE(worker->Process(Set()).ok());
  EXPECT_EQ(worker->summary().received, 4u);
  EXPECT_EQ(worker->summary().built, 1u);
}

}  // namespace
}  // namespace hullcast::recon
