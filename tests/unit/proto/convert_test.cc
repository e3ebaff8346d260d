#include "proto/convert.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/unit/proto/samples.h"

namespace hullcast::proto {
namespace {

using ::testing::HasSubstr;
using namespace hullcast::proto::testing;

TEST(CameraConvert, RoundTripIsExact) {
  const Camera cam = SampleCamera();
  const v1::CameraInfo info = ToCameraInfo(cam, {"cam3", CameraIndex(3), "SN42", "host-b"});
  EXPECT_EQ(info.schema_version(), kSchemaVersion);
  EXPECT_EQ(info.k_size(), 9);
  EXPECT_EQ(info.distortion_size(), 5);  // no rational part
  ASSERT_TRUE(Validate(info).ok()) << Validate(info).ToString();

  // Through the wire bytes, not just the message object.
  auto parsed = ParseMessage<v1::CameraInfo>(info.SerializeAsString());
  ASSERT_TRUE(parsed.ok()) << parsed.status().ToString();
  auto back = CameraFromInfo(*parsed);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(back->width, 640);
  EXPECT_EQ(back->height, 480);
  EXPECT_EQ(back->K, cam.K);
  EXPECT_EQ(back->distortion.coeffs, cam.distortion.coeffs);
  EXPECT_EQ(back->cam_from_world.rotation, cam.cam_from_world.rotation);
  EXPECT_EQ(back->cam_from_world.translation, cam.cam_from_world.translation);
  const CameraIdentity id = IdentityFromInfo(*parsed);
  EXPECT_EQ(id.id, "cam3");
  EXPECT_EQ(id.index, CameraIndex(3));
  EXPECT_EQ(id.serial, "SN42");
  EXPECT_EQ(id.host, "host-b");
}

TEST(CameraConvert, DistortionLengthFollowsModel) {
  Camera cam = SampleCamera();
  cam.distortion.coeffs = {};
  EXPECT_EQ(ToCameraInfo(cam, {}).distortion_size(), 0);
  cam.distortion.coeffs[6] = 0.01;  // rational model
  v1::CameraInfo info = ToCameraInfo(cam, {});
  EXPECT_EQ(info.distortion_size(), 8);
  auto back = CameraFromInfo(info);
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->distortion.coeffs, cam.distortion.coeffs);
  // Four coefficients (k1 k2 p1 p2) are accepted, the rest are zero.
  info.clear_distortion();
  for (double d : {0.1, 0.2, 0.3, 0.4}) info.add_distortion(d);
  back = CameraFromInfo(info);
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->distortion.coeffs, (std::array<double, 8>{0.1, 0.2, 0.3, 0.4, 0, 0, 0, 0}));
}

TEST(CameraConvert, RejectsMalformedCameras) {
  const v1::CameraInfo good = SampleCameraInfo();
  struct Case {
    const char* name;
    std::function<void(v1::CameraInfo&)> edit;
    const char* error;
  };
  const std::vector<Case> cases = {
      {"k size", [](auto& m) { m.mutable_k()->RemoveLast(); }, "k has 8 values"},
      {"k not triangular", [](auto& m) { m.set_k(3, 1.0); }, "upper triangular"},
      {"negative focal", [](auto& m) { m.set_k(0, -800); }, "focal"},
      {"nan in k", [](auto& m) { m.set_k(2, std::nan("")); }, "not finite"},
      {"distortion count", [](auto& m) { m.mutable_distortion()->RemoveLast(); m.mutable_distortion()->RemoveLast(); },
       "3 coefficients"},
      {"zero width", [](auto& m) { m.set_width(0); }, "image size"},
      {"no pose", [](auto& m) { m.clear_cam_from_world(); }, "cam_from_world missing"},
      {"rotation size", [](auto& m) { m.mutable_cam_from_world()->mutable_rotation()->RemoveLast(); }, "rotation has 8"},
      {"translation size", [](auto& m) { m.mutable_cam_from_world()->add_translation(1); }, "translation has 4"},
      {"not orthonormal", [](auto& m) { m.mutable_cam_from_world()->set_rotation(0, 2.0); }, "orthonormal"},
      {"reflection", [](auto& m) {
         for (int c = 0; c < 3; ++c) m.mutable_cam_from_world()->set_rotation(c, -m.cam_from_world().rotation(c));
       }, "det"},
      {"schema version", [](auto& m) { m.set_schema_version(2); }, "schema_version 2"},
      {"no schema version", [](auto& m) { m.clear_schema_version(); }, "schema_version 0"},
  };
  for (const auto& c : cases) {
    v1::CameraInfo m = good;
    c.edit(m);
    auto r = CameraFromInfo(m);
    ASSERT_FALSE(r.ok()) << c.name;
    EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument) << c.name;
    EXPECT_THAT(r.status().message(), HasSubstr(c.error)) << c.name << ": " << r.status().ToString();
    EXPECT_FALSE(Validate(m).ok()) << c.name;
  }
}

TEST(CameraConvert, CalibrationOrdersByIndexAndChecksIndices) {
  v1::Calibration calib = SampleCalibration(3);
  ASSERT_TRUE(Validate(calib).ok()) << Validate(calib).ToString();
  auto cams = CamerasFromCalibration(calib);
  ASSERT_TRUE(cams.ok()) << cams.status().ToString();
  ASSERT_EQ(cams->size(), 3u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ((*cams)[i].cam_from_world.rotation, SampleCamera(0.3 + i).cam_from_world.rotation) << i;
  }
  calib.mutable_cameras(0)->set_index(1);  // duplicate index 1
  auto bad = CamerasFromCalibration(calib);
  ASSERT_FALSE(bad.ok());
  EXPECT_THAT(bad.status().message(), HasSubstr("indices must be unique"));
  calib = SampleCalibration(3);
  calib.mutable_cameras(0)->set_index(5);  // out of range
  EXPECT_FALSE(CamerasFromCalibration(calib).ok());
  calib = SampleCalibration(3);
  calib.mutable_cameras(1)->set_id("cam0");
  EXPECT_THAT(Validate(calib).message(), HasSubstr("duplicate camera id"));
}

TEST(SilhouetteConvert, RoundTripWithinFloatPrecision) {
  const Silhouette s = SampleSilhouette();
  const v1::SilhouetteFrame frame = SampleSilhouetteFrame();
  auto parsed = ParseAndValidate<v1::SilhouetteFrame>(frame.SerializeAsString());
  ASSERT_TRUE(parsed.ok()) << parsed.status().ToString();
  auto back = SilhouetteFromProto(*parsed);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  ASSERT_EQ(back->size(), s.size());
  for (size_t p = 0; p < s.size(); ++p) {
    ASSERT_EQ((*back)[p].outer.size(), s[p].outer.size());
    ASSERT_EQ((*back)[p].holes.size(), s[p].holes.size());
    for (size_t i = 0; i < s[p].outer.size(); ++i) {
      // float keeps these pixel coordinates (< 1024) to ~6e-5 px.
      EXPECT_NEAR(((*back)[p].outer[i] - s[p].outer[i]).norm(), 0.0, 1e-4);
    }
    EXPECT_GT(SignedArea((*back)[p].outer), 0);
    for (const Ring& h : (*back)[p].holes) EXPECT_LT(SignedArea(h), 0);
  }
  EXPECT_NEAR(back->front().Area(), 100 * 100 - 40 * 40, 1e-6);
}

TEST(SilhouetteConvert, ReorientsOppositeWinding) {
  Silhouette s = SampleSilhouette();
  Reverse(s[0].outer);
  Reverse(s[0].holes[0]);
  v1::SilhouetteFrame frame = SampleSilhouetteFrame();
  SilhouetteToProto(s, &frame);
  auto back = SilhouetteFromProto(frame);
  ASSERT_TRUE(back.ok());
  EXPECT_GT(SignedArea((*back)[0].outer), 0);
  EXPECT_LT(SignedArea((*back)[0].holes[0]), 0);
}

TEST(SilhouetteConvert, RejectsMalformedRings) {
  struct Case {
    const char* name;
    std::function<void(v1::SilhouetteFrame&)> edit;
    const char* error;
  };
  const std::vector<Case> cases = {
      {"two points", [](auto& m) { m.mutable_polygons(1)->mutable_outer()->mutable_xy()->Truncate(4); }, "needs at least 3"},
      {"odd count", [](auto& m) { m.mutable_polygons(0)->mutable_outer()->add_xy(1); }, "odd number"},
      {"hole too small", [](auto& m) { m.mutable_polygons(0)->mutable_holes(0)->mutable_xy()->Truncate(2); }, "holes[0]"},
      {"no outer", [](auto& m) { m.mutable_polygons(0)->clear_outer(); }, "outer ring missing"},
      {"outside image", [](auto& m) { m.mutable_polygons(0)->mutable_outer()->set_xy(0, 5000); }, "outside"},
      {"nan", [](auto& m) { m.mutable_polygons(0)->mutable_outer()->set_xy(1, std::nanf("")); }, "non-finite"},
      {"zero area", [](auto& m) {
         auto* xy = m.mutable_polygons(1)->mutable_outer()->mutable_xy();
         xy->Clear();
         for (float v : {1.f, 1.f, 2.f, 2.f, 3.f, 3.f}) xy->Add(v);
       }, "zero area"},
      {"no size", [](auto& m) { m.set_width(0); }, "image size"},
      {"no camera id", [](auto& m) { m.clear_camera_id(); }, "empty camera_id"},
      {"bad jpeg", [](auto& m) { m.set_jpeg("PNG...."); }, "SOI"},
      {"bad downscale", [](auto& m) { m.set_jpeg_downscale(0); }, "jpeg_downscale"},
      {"schema", [](auto& m) { m.set_schema_version(0); }, "schema_version"},
  };
  for (const auto& c : cases) {
    v1::SilhouetteFrame m = SampleSilhouetteFrame();
    c.edit(m);
    auto r = SilhouetteFromProto(m);
    ASSERT_FALSE(r.ok()) << c.name;
    EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument) << c.name;
    EXPECT_THAT(r.status().message(), HasSubstr(c.error)) << c.name << ": " << r.status().ToString();
  }
}

TEST(MeshConvert, RoundTripWithColours) {
  const TriangleMesh mesh = SampleMesh();
  v1::MeshFrame frame = SampleMeshFrame();
  EXPECT_EQ(frame.vertices_size(), 24);
  EXPECT_EQ(frame.faces_size(), 36);
  EXPECT_EQ(frame.colors().size(), 24u);
  auto parsed = ParseAndValidate<v1::MeshFrame>(frame.SerializeAsString());
  ASSERT_TRUE(parsed.ok()) << parsed.status().ToString();
  auto back = MeshFromProto(*parsed);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  ASSERT_EQ(back->num_vertices(), mesh.num_vertices());
  ASSERT_EQ(back->num_faces(), mesh.num_faces());
  for (size_t i = 0; i < mesh.num_vertices(); ++i) {
    EXPECT_EQ(back->positions[i], mesh.positions[i]);  // 0 and 0.5 are exact in float
    EXPECT_EQ(back->colors[i], mesh.colors[i]);
  }
  EXPECT_EQ(back->faces, mesh.faces);
  EXPECT_EQ(parsed->times().extra(0).stage(), "viewing_edges");
}

TEST(MeshConvert, ColoursOnlyWhenComplete) {
  TriangleMesh mesh = SampleMesh();
  mesh.colors.pop_back();  // inconsistent: not one per vertex
  v1::MeshFrame frame;
  frame.set_schema_version(kSchemaVersion);
  MeshToProto(mesh, &frame);
  EXPECT_TRUE(frame.colors().empty());
  auto back = MeshFromProto(frame);
  ASSERT_TRUE(back.ok());
  EXPECT_FALSE(back->has_colors());
}

TEST(MeshConvert, RejectsMalformedGeometry) {
  struct Case {
    const char* name;
    std::function<void(v1::MeshFrame&)> edit;
    StatusCode code;
    const char* error;
  };
  const std::vector<Case> cases = {
      {"face index", [](auto& m) { m.set_faces(5, 8); }, StatusCode::kInvalidArgument, "references vertex 8 of 8"},
      {"vertex count", [](auto& m) { m.add_vertices(1); }, StatusCode::kInvalidArgument, "not a multiple of 3"},
      {"face count", [](auto& m) { m.add_faces(0); }, StatusCode::kInvalidArgument, "not a multiple of 3"},
      {"colours", [](auto& m) { m.mutable_colors()->push_back('x'); }, StatusCode::kInvalidArgument, "colour bytes"},
      {"nan", [](auto& m) { m.set_vertices(4, std::nanf("")); }, StatusCode::kInvalidArgument, "non-finite"},
      {"raw with draco", [](auto& m) { m.set_draco("x"); }, StatusCode::kInvalidArgument, "Draco payload"},
      {"unknown encoding", [](auto& m) { m.set_encoding(static_cast<v1::GeometryEncoding>(7)); },
       StatusCode::kInvalidArgument, "unknown geometry encoding 7"},
      {"draco without payload", [](auto& m) {
         m.Clear();
         m.set_schema_version(kSchemaVersion);
         m.set_encoding(v1::GEOMETRY_ENCODING_DRACO);
       }, StatusCode::kInvalidArgument, "without a payload"},
      {"draco garbage", [](auto& m) {
         m.clear_vertices();
         m.clear_faces();
         m.clear_colors();
         m.set_encoding(v1::GEOMETRY_ENCODING_DRACO);
         m.set_draco("DRACO...");
       }, StatusCode::kDataLoss, "Draco decode"},
      {"schema", [](auto& m) { m.set_schema_version(3); }, StatusCode::kInvalidArgument, "schema_version 3"},
  };
  for (const auto& c : cases) {
    v1::MeshFrame m = SampleMeshFrame();
    c.edit(m);
    auto r = MeshFromProto(m);
    ASSERT_FALSE(r.ok()) << c.name;
    EXPECT_EQ(r.status().code(), c.code) << c.name << ": " << r.status().ToString();
    EXPECT_THAT(r.status().message(), HasSubstr(c.error)) << c.name << ": " << r.status().ToString();
  }
}

TEST(RigidConvert, RoundTrip) {
  Rigid3d r;
  r.rotation = Eigen::AngleAxisd(1.1, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  r.translation = Eigen::Vector3d(-1, 0.5, 2);
  v1::Rigid3 m;
  RigidToProto(r, &m);
  auto back = RigidFromProto(m);
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->rotation, r.rotation);
  EXPECT_EQ(back->translation, r.translation);
  // Row-major: element (0, 1) is the second value.
  EXPECT_EQ(m.rotation(1), r.rotation(0, 1));
}

}  // namespace
}  // namespace hullcast::proto
