// Worker without sockets: dino-sparse silhouettes as a ViewSet → MeshFrame
// (geometry, stats, stage times), partial sets, skipped views, bad input.
#include "recon/worker.h"

#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/clock.h"
#include "core/mesh.h"
#include "proto/convert.h"
#include "recon/contours.h"
#include "tests/unit/recon/recon_test_support.h"
#include "tests/unit/recon/synthetic_scenes.h"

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
      auto f = testing::SilhouetteFrameOf(CamId(i), static_cast<uint32_t>(i), v.camera, v.mask);
      ASSERT_TRUE(f.ok()) << f.status().ToString();
      f->set_frame_id(7);
      f->set_receive_wall_ns(1000 + static_cast<int64_t>(i));
      f->set_publish_wall_ns(2000 + static_cast<int64_t>(i));
      frames_->push_back(std::move(f).value());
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

TEST(WorkerOptions, ReadConfigReadsTheFinishingKeys) {
  WorkerOptions o;
  EXPECT_TRUE(o.colour);
  EXPECT_EQ(o.encoding, v1::GEOMETRY_ENCODING_RAW);
  ASSERT_TRUE(o.ReadConfig(YAML::Load("{colour: false, encoding: draco, draco_position_bits: 12, draco_speed: 3}"), "recon")
                  .ok());
  EXPECT_FALSE(o.colour);
  EXPECT_EQ(o.encoding, v1::GEOMETRY_ENCODING_DRACO);
  EXPECT_EQ(o.draco.position_bits, 12);
  EXPECT_EQ(o.draco.speed, 3);
  EXPECT_TRUE(o.ReadConfig(YAML::Load("{workers: 3}"), "recon").ok());  // other keys are FromConfig's
  EXPECT_EQ(o.encoding, v1::GEOMETRY_ENCODING_DRACO);                    // missing keys keep their values
  const Status bad = o.ReadConfig(YAML::Load("{encoding: zip}"), "studio.yaml: recon");
  EXPECT_THAT(bad.message(), ::testing::HasSubstr("encoding"));
  EXPECT_FALSE(o.ReadConfig(YAML::Load("{draco_position_bits: 40}"), "recon").ok());
  EXPECT_FALSE(o.ReadConfig(YAML::Load("{colour: maybe}"), "recon").ok());
  EXPECT_TRUE(WorkerOptions::ConfigKeys().count("encoding"));
}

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
  v1::ViewSet set = Set();
  set.set_previous_frame_id(5);
  auto mesh = worker->ProcessMessage(set.SerializeAsString());
  ASSERT_TRUE(mesh.ok()) << mesh.status().ToString();
  EXPECT_TRUE(proto::Validate(*mesh).ok());
  EXPECT_EQ(mesh->frame_id(), 7u);
  // The assembler's previous frame travels on to the sequencer (its gap rule).
  EXPECT_EQ(mesh->previous_assembled_frame_id(), 5u);
  EXPECT_FALSE(mesh->has_previous_frame_id());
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

// A ViewSet that waited longer than max_age_ns (hidden queues of a saturated
// pool) is dropped unbuilt and counted as stale, not as an error.
TEST_F(WorkerTest, StaleViewSetIsDroppedAndCounted) {
  WorkerOptions o;
  o.max_age_ns = 200'000'000;
  auto worker = Worker::Create(*calibration_, o);
  ASSERT_TRUE(worker.ok());
  v1::ViewSet old = Set();
  old.set_assembled_wall_ns(WallNanos() - 10'000'000'000);  // 10 s ago
  old.set_previous_frame_id(5);
  std::optional<v1::MeshFrame> notice;
  auto r = worker->Process(old, &notice);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kDeadlineExceeded);
  EXPECT_EQ(worker->summary().stale, 1u);
  EXPECT_EQ(worker->summary().errors, 0u);
  // The sequencer hears of it (recon/sequencer.h "Drop notices"): a
  // geometry-less MeshFrame with the id, the assembler's previous frame and
  // the assembled time.
  ASSERT_TRUE(notice.has_value());
  EXPECT_EQ(notice->frame_id(), 7u);
  EXPECT_EQ(notice->previous_assembled_frame_id(), 5u);
  EXPECT_EQ(notice->times().assembled_wall_ns(), old.assembled_wall_ns());
  EXPECT_EQ(notice->faces_size(), 0);
  EXPECT_EQ(notice->vertices_size(), 0);
  EXPECT_TRUE(proto::Validate(*notice).ok());
  v1::ViewSet fresh = Set();
  fresh.set_assembled_wall_ns(WallNanos());
  EXPECT_TRUE(worker->Process(fresh, &notice).ok());
  EXPECT_FALSE(notice.has_value());  // built: no notice
  EXPECT_EQ(worker->summary().built, 1u);
  o.max_age_ns = -1;
  EXPECT_FALSE(Worker::Create(*calibration_, o).ok());
}

TEST_F(WorkerTest, BadInputIsAnErrorAndTheWorkerGoesOn) {
  auto worker = Worker::Create(*calibration_, {});
  ASSERT_TRUE(worker.ok());
  std::optional<v1::MeshFrame> notice = v1::MeshFrame();
  // A payload that does not parse names no frame: no notice.
  EXPECT_FALSE(worker->ProcessMessage(std::string("\x1a\xff\xff\xff\xff\x0f", 6), &notice).ok());
  EXPECT_FALSE(notice.has_value());
  v1::ViewSet inconsistent = Set({2});
  inconsistent.set_partial(false);  // missing cameras but not partial: invalid
  EXPECT_FALSE(worker->Process(inconsistent).ok());
  v1::ViewSet one;
  one.set_schema_version(proto::kSchemaVersion);
  one.set_frame_id(7);
  *one.add_views() = (*frames_)[0];
  one.set_previous_frame_id(6);
  EXPECT_FALSE(worker->ProcessMessage(one.SerializeAsString(), &notice).ok());  // one view: below min_views
  ASSERT_TRUE(notice.has_value());  // a failed frame: the sequencer need not wait for it
  EXPECT_EQ(notice->frame_id(), 7u);
  EXPECT_EQ(notice->previous_assembled_frame_id(), 6u);
  EXPECT_EQ(worker->summary().errors, 3u);
  EXPECT_TRUE(worker->Process(Set()).ok());
  EXPECT_EQ(worker->summary().received, 4u);
  EXPECT_EQ(worker->summary().built, 1u);
}

// An empty stage (every view sees nothing: an actor not yet in view) is a
// valid, empty mesh; EPVH's closed flag is false for it, but the worker
// counts it as empty, not as not closed.
TEST_F(WorkerTest, EmptyStageIsCountedAsEmptyNotAsNotClosed) {
  auto worker = Worker::Create(*calibration_, {});
  ASSERT_TRUE(worker.ok());
  v1::ViewSet nothing = Set();
  for (auto& v : *nothing.mutable_views()) v.clear_polygons();
  std::optional<v1::MeshFrame> notice;
  auto mesh = worker->Process(nothing, &notice);
  ASSERT_TRUE(mesh.ok()) << mesh.status().ToString();
  EXPECT_FALSE(notice.has_value());
  EXPECT_EQ(mesh->faces_size(), 0);
  EXPECT_FALSE(mesh->stats().closed());  // EPVH's flag travels unchanged
  EXPECT_EQ(worker->summary().built, 1u);
  EXPECT_EQ(worker->summary().empty, 1u);
  EXPECT_EQ(worker->summary().not_closed, 0u);
  ASSERT_TRUE(worker->Process(Set()).ok());
  EXPECT_EQ(worker->summary().empty, 1u);
  EXPECT_NE(worker->summary().ToString().find("empty 1"), std::string::npos);
}

// Finishing in the live path: two spheres of different colours seen by 8
// cameras whose SilhouetteFrames carry JPEGs the way the capture daemon makes
// them (capture/jpeg.cc: INTER_AREA downscale by an integer factor, then
// OpenCV's JPEG encoder on BGR).
class WorkerColourTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    testing::Solid a, b;
    a.centre = {-0.35, 0, 0};
    a.radii = Eigen::Vector3d::Constant(0.3);
    b.centre = {0.35, 0, 0};
    b.radii = Eigen::Vector3d::Constant(0.3);
    const testing::Shape shape{a, b};
    scene_ = new Scene();
    const std::vector<Camera> cams = testing::RingRig(8, 3.0, 25, 300, 240, 240);
    for (size_t i = 0; i < cams.size(); ++i) {
      scene_->calibration.push_back({CamId(i), cams[i]});
      auto f = testing::SilhouetteFrameOf(CamId(i), static_cast<uint32_t>(i), cams[i],
                                          testing::RenderMask(shape, cams[i]));
      ASSERT_TRUE(f.ok()) << f.status().ToString();
      f->set_frame_id(3);
      scene_->frames.push_back(std::move(f).value());
      scene_->images.push_back(testing::RenderColour(shape, kColours, cams[i]));
    }
  }
  static void TearDownTestSuite() { delete scene_; }

  static std::string Jpeg(const cv::Mat& bgr, int downscale) {
    cv::Mat small = bgr;
    if (downscale > 1) cv::resize(bgr, small, cv::Size(bgr.cols / downscale, bgr.rows / downscale), 0, 0, cv::INTER_AREA);
    std::vector<uint8_t> bytes;
    EXPECT_TRUE(cv::imencode(".jpg", small, bytes, {cv::IMWRITE_JPEG_QUALITY, 85}));
    return std::string(bytes.begin(), bytes.end());
  }
  // The ViewSet with every view's JPEG at `downscale` (0 = no JPEGs).
  static v1::ViewSet Set(int downscale) {
    v1::ViewSet s;
    s.set_schema_version(proto::kSchemaVersion);
    s.set_frame_id(3);
    for (size_t i = 0; i < scene_->frames.size(); ++i) {
      s.add_expected_camera_ids(CamId(i));
      v1::SilhouetteFrame* f = s.add_views();
      *f = scene_->frames[i];
      if (downscale > 0) {
        f->set_jpeg(Jpeg(scene_->images[i], downscale));
        f->set_jpeg_downscale(static_cast<uint32_t>(downscale));
      }
    }
    return s;
  }
  // Share of vertices whose colour is their sphere's (within 40 levels).
  static double RightColours(const TriangleMesh& m) {
    size_t right = 0;
    for (size_t v = 0; v < m.num_vertices(); ++v) {
      const cv::Vec3b& want = m.positions[v].x() < 0 ? kColours[0] : kColours[1];
      const Rgb8& got = m.colors[v];
      right += std::abs(got[0] - want[0]) < 40 && std::abs(got[1] - want[1]) < 40 && std::abs(got[2] - want[2]) < 40;
    }
    return m.num_vertices() ? double(right) / m.num_vertices() : 0.0;
  }
  static bool HasStage(const v1::MeshFrame& f, const std::string& name) {
    for (const auto& e : f.times().extra()) {
      if (e.stage() == name) return e.wall_ns() >= f.times().recon_start_wall_ns() && e.wall_ns() <= f.times().recon_end_wall_ns();
    }
    return false;
  }

  struct Scene {
    std::vector<CameraCalibration> calibration;
    std::vector<v1::SilhouetteFrame> frames;
    std::vector<cv::Mat> images;  // BGR, full size
  };
  static inline const std::vector<cv::Vec3b> kColours{{200, 30, 30}, {30, 200, 30}};  // RGB
  static Scene* scene_;
};
WorkerColourTest::Scene* WorkerColourTest::scene_ = nullptr;

TEST_F(WorkerColourTest, JpegViewsColourTheMeshByMedianOverVisibleCameras) {
  for (int downscale : {1, 2, 3}) {
    SCOPED_TRACE("downscale " + std::to_string(downscale));
    auto worker = Worker::Create(scene_->calibration, {});
    ASSERT_TRUE(worker.ok()) << worker.status().ToString();
    auto frame = worker->Process(Set(downscale));
    ASSERT_TRUE(frame.ok()) << frame.status().ToString();
    EXPECT_TRUE(proto::Validate(*frame).ok());
    EXPECT_EQ(frame->encoding(), v1::GEOMETRY_ENCODING_RAW);
    auto mesh = proto::MeshFromProto(*frame);
    ASSERT_TRUE(mesh.ok()) << mesh.status().ToString();
    ASSERT_EQ(mesh->colors.size(), mesh->num_vertices());
    EXPECT_GE(RightColours(*mesh), 0.95);
    EXPECT_TRUE(HasStage(*frame, "colour"));
    EXPECT_EQ(worker->summary().coloured, 1u);
    EXPECT_EQ(worker->summary().bad_images, 0u);
  }
}

// The colour pass decodes only the silhouette's bounding box: the colours are
// exactly those of decoding every pixel (a margin wider than the image), at
// every capture downscale; at decode scale 2 (libjpeg's 1/2 IDCT) they are
// still the spheres' colours.
TEST_F(WorkerColourTest, CroppedAndScaledDecodesKeepTheColours) {
  for (int downscale : {1, 2, 3}) {
    SCOPED_TRACE("downscale " + std::to_string(downscale));
    WorkerOptions whole;
    whole.colour_crop_margin_px = 1e6;
    WorkerOptions scaled;
    scaled.colour_decode_scale = 2;
    auto w_crop = Worker::Create(scene_->calibration, {});
    auto w_whole = Worker::Create(scene_->calibration, whole);
    auto w_scaled = Worker::Create(scene_->calibration, scaled);
    ASSERT_TRUE(w_crop.ok() && w_whole.ok() && w_scaled.ok());
    auto cropped = w_crop->Process(Set(downscale));
    auto all = w_whole->Process(Set(downscale));
    auto half = w_scaled->Process(Set(downscale));
    ASSERT_TRUE(cropped.ok() && all.ok() && half.ok());
    ASSERT_FALSE(cropped->colors().empty());
    EXPECT_EQ(cropped->colors(), all->colors());
    auto mesh = proto::MeshFromProto(*half);
    ASSERT_TRUE(mesh.ok()) << mesh.status().ToString();
    ASSERT_EQ(mesh->colors.size(), mesh->num_vertices());
    EXPECT_GE(RightColours(*mesh), 0.95);
    EXPECT_EQ(w_scaled->summary().bad_images, 0u);
  }
  WorkerOptions bad;
  bad.colour_decode_scale = 3;
  EXPECT_FALSE(Worker::Create(scene_->calibration, bad).ok());
  bad = {};
  EXPECT_FALSE(bad.ReadConfig(YAML::Load("{colour_decode_scale: 5}"), "recon").ok());
  ASSERT_TRUE(bad.ReadConfig(YAML::Load("{colour_decode_scale: 4}"), "recon").ok());
  EXPECT_EQ(bad.colour_decode_scale, 4);
}

TEST_F(WorkerColourTest, NoJpegOrColourOffGivesNoColours) {
  auto worker = Worker::Create(scene_->calibration, {});
  ASSERT_TRUE(worker.ok());
  auto plain = worker->Process(Set(0));
  ASSERT_TRUE(plain.ok()) << plain.status().ToString();
  EXPECT_TRUE(plain->colors().empty());
  EXPECT_FALSE(HasStage(*plain, "colour"));
  WorkerOptions off;
  off.colour = false;
  auto w2 = Worker::Create(scene_->calibration, off);
  ASSERT_TRUE(w2.ok());
  auto uncoloured = w2->Process(Set(2));
  ASSERT_TRUE(uncoloured.ok()) << uncoloured.status().ToString();
  EXPECT_TRUE(uncoloured->colors().empty());
  EXPECT_EQ(worker->summary().coloured + w2->summary().coloured, 0u);
  EXPECT_EQ(plain->faces_size(), uncoloured->faces_size());
}

TEST_F(WorkerColourTest, BadImagesAreCountedAndTheOthersStillColour) {
  auto worker = Worker::Create(scene_->calibration, {});
  ASSERT_TRUE(worker.ok());
  v1::ViewSet set = Set(2);
  set.mutable_views(1)->set_jpeg(std::string("\xFF\xD8\xFF\xE0 not a jpeg body at all", 30));  // passes Validate, no image
  set.mutable_views(4)->set_jpeg_downscale(1);  // a half-size image declared full size: wrong size
  set.mutable_views(6)->clear_jpeg();           // no image from this camera
  set.mutable_views(6)->set_jpeg_downscale(0);
  auto frame = worker->Process(set);
  ASSERT_TRUE(frame.ok()) << frame.status().ToString();
  EXPECT_EQ(worker->summary().bad_images, 2u);
  EXPECT_EQ(worker->summary().coloured, 1u);
  EXPECT_EQ(frame->stats().camera_count(), 8u);  // geometry from every view
  auto mesh = proto::MeshFromProto(*frame);
  ASSERT_TRUE(mesh.ok());
  ASSERT_EQ(mesh->colors.size(), mesh->num_vertices());
  EXPECT_GE(RightColours(*mesh), 0.9);
  // Every image bad: geometry without colour, the worker goes on.
  for (auto& v : *set.mutable_views()) {
    v.set_jpeg(std::string("\xFF\xD8\xFF\xE0 garbage", 12));
    v.set_jpeg_downscale(2);
  }
  auto none = worker->Process(set);
  ASSERT_TRUE(none.ok()) << none.status().ToString();
  EXPECT_TRUE(none->colors().empty());
  EXPECT_GT(none->faces_size(), 0);
  EXPECT_EQ(worker->summary().built, 2u);
}

TEST_F(WorkerColourTest, DracoEncodingKeepsVerticesFacesAndColours) {
  auto raw_worker = Worker::Create(scene_->calibration, {});
  ASSERT_TRUE(raw_worker.ok());
  auto raw = raw_worker->Process(Set(2));
  ASSERT_TRUE(raw.ok()) << raw.status().ToString();
  WorkerOptions o;
  o.encoding = v1::GEOMETRY_ENCODING_DRACO;
  auto worker = Worker::Create(scene_->calibration, o);
  ASSERT_TRUE(worker.ok()) << worker.status().ToString();
  auto frame = worker->Process(Set(2));
  ASSERT_TRUE(frame.ok()) << frame.status().ToString();
  EXPECT_TRUE(proto::Validate(*frame).ok());
  EXPECT_EQ(frame->encoding(), v1::GEOMETRY_ENCODING_DRACO);
  EXPECT_EQ(frame->vertices_size(), 0);
  EXPECT_EQ(frame->faces_size(), 0);
  EXPECT_FALSE(frame->draco().empty());
  EXPECT_LT(frame->ByteSizeLong(), raw->ByteSizeLong());
  EXPECT_TRUE(HasStage(*frame, "draco_encode"));
  EXPECT_TRUE(frame->stats().closed());
  auto a = proto::MeshFromProto(*raw);
  auto b = proto::MeshFromProto(*frame);
  ASSERT_TRUE(a.ok() && b.ok());
  // The sequential coder keeps vertex and face order (TrackFrames index vertices).
  ASSERT_EQ(a->num_vertices(), b->num_vertices());
  ASSERT_EQ(a->num_faces(), b->num_faces());
  EXPECT_EQ(a->faces, b->faces);
  double worst = 0;
  for (size_t v = 0; v < a->num_vertices(); ++v) worst = std::max(worst, (a->positions[v] - b->positions[v]).norm());
  EXPECT_LT(worst, 1e-3);  // 14-bit quantisation of a ~1.3 m box: < 0.1 mm per axis
  EXPECT_EQ(a->colors, b->colors);
  const TopologyReport topo = AnalyzeTopology(*b);
  EXPECT_TRUE(topo.closed && topo.manifold);
  WorkerOptions bad;
  bad.draco.position_bits = 0;
  EXPECT_FALSE(Worker::Create(scene_->calibration, bad).ok());
}

}  // namespace
}  // namespace hullcast::recon
