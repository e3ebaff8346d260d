// Valid sample messages of every root type, for the proto tests.
#pragma once

#include <cmath>
#include <string>

#include <Eigen/Geometry>

#include "proto/convert.h"
#include "proto/messages.h"

namespace hullcast::proto::testing {

inline Camera SampleCamera(double yaw = 0.3) {
  Camera cam;
  cam.width = 640;
  cam.height = 480;
  cam.K << 800.5, 0.25, 320.1, 0, 801.5, 239.7, 0, 0, 1;
  cam.distortion.coeffs = {-0.12, 0.03, 0.001, -0.002, 0.0005, 0, 0, 0};
  cam.cam_from_world.rotation =
      (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()) * Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  cam.cam_from_world.translation = Eigen::Vector3d(0.1, -0.2, 3.0);
  return cam;
}

inline v1::CameraInfo SampleCameraInfo(uint32_t index = 0) {
  return ToCameraInfo(SampleCamera(0.3 + index), {"cam" + std::to_string(index), CameraIndex(index), "SN" + std::to_string(index), "host-a"});
}

inline v1::Calibration SampleCalibration(int n = 3) {
  v1::Calibration c;
  c.set_schema_version(kSchemaVersion);
  c.set_room("test");
  for (int i = n - 1; i >= 0; --i) *c.add_cameras() = SampleCameraInfo(i);  // not in index order
  return c;
}

// A square 100 px wide with a square hole, and a triangle.
inline Silhouette SampleSilhouette() {
  Silhouette s(2);
  s[0].outer = {{100, 100}, {200, 100}, {200, 200}, {100, 200}};
  s[0].holes = {{{130, 130}, {130, 170}, {170, 170}, {170, 130}}};
  s[1].outer = {{300.25, 50.5}, {400.75, 60.125}, {350.5, 150.0625}};
  for (auto& p : s) p.Orient();
  return s;
}

inline v1::SilhouetteFrame SampleSilhouetteFrame(const std::string& camera_id = "cam0", uint64_t frame = 42) {
  v1::SilhouetteFrame f;
  f.set_schema_version(kSchemaVersion);
  f.set_camera_id(camera_id);
  f.set_camera_index(0);
  f.set_frame_id(frame);
  f.set_exposure_camera_ns(123456789);
  f.set_receive_wall_ns(1700000000000000000);
  f.set_publish_wall_ns(1700000000001000000);
  f.set_width(640);
  f.set_height(480);
  SilhouetteToProto(SampleSilhouette(), &f);
  f.set_jpeg(std::string("\xFF\xD8\xFF\xE0 fake jpeg body", 20));
  f.set_jpeg_downscale(2);
  return f;
}

inline v1::ViewSet SampleViewSet() {
  v1::ViewSet v;
  v.set_schema_version(kSchemaVersion);
  v.set_frame_id(42);
  v.set_assembled_wall_ns(1700000000002000000);
  for (const char* id : {"cam0", "cam1", "cam2"}) v.add_expected_camera_ids(id);
  *v.add_views() = SampleSilhouetteFrame("cam0");
  *v.add_views() = SampleSilhouetteFrame("cam1");
  v.add_missing_camera_ids("cam2");
  v.set_partial(true);
  return v;
}

// Closed cube, outward-oriented, with colours.
inline TriangleMesh SampleMesh() {
  TriangleMesh m;
  for (int i = 0; i < 8; ++i) m.AddVertex(Eigen::Vector3d(i & 1, (i >> 1) & 1, (i >> 2) & 1) * 0.5);
  const int f[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                        {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  for (const auto& t : f) m.AddFace(VertexId(t[0]), VertexId(t[1]), VertexId(t[2]));
  for (int i = 0; i < 8; ++i) m.colors.push_back({static_cast<uint8_t>(i * 30), 128, static_cast<uint8_t>(255 - i)});
  return m;
}

inline v1::MeshFrame SampleMeshFrame() {
  v1::MeshFrame f;
  f.set_schema_version(kSchemaVersion);
  f.set_frame_id(42);
  f.mutable_times()->set_trigger_wall_ns(1);
  f.mutable_times()->set_published_wall_ns(9);
  auto* extra = f.mutable_times()->add_extra();
  extra->set_stage("viewing_edges");
  extra->set_wall_ns(4);
  MeshToProto(SampleMesh(), &f);
  f.mutable_stats()->set_closed(true);
  f.mutable_stats()->set_manifold(true);
  f.mutable_stats()->set_camera_count(2);
  f.add_camera_ids("cam0");
  f.add_camera_ids("cam1");
  return f;
}

inline v1::TrackFrame SampleTrackFrame() {
  v1::TrackFrame t;
  t.set_schema_version(kSchemaVersion);
  t.set_frame_id(42);
  t.set_vertex_count(8);
  for (uint32_t id : {3u, 7u}) {
    auto* s = t.add_segments();
    s->set_id(id);
    s->set_reliability(0.75f);
    s->set_seed_frame_id(10);
    RigidToProto(Rigid3d(), s->mutable_frame_from_seed());
    s->set_vertex_count(4);
  }
  for (int i = 0; i < 8; ++i) t.add_vertex_segments(i < 4 ? 3 : (i == 7 ? kNoSegment : 7));
  t.mutable_overlaps()->add_vertex_ids(2);
  t.mutable_overlaps()->add_segment_ids(7);
  t.mutable_overlaps()->add_weights(0.5f);
  auto* pts = t.mutable_points();
  pts->add_track_ids(100);
  pts->add_vertex_ids(5);
  pts->add_track_ids(101);
  pts->add_vertex_ids(kNoVertex);
  for (float v : {0.1f, 0.2f, 0.3f, 0.4f, 0.5f, 0.6f}) pts->add_positions(v);
  auto* traj = t.add_trajectories();
  traj->set_track_id(100);
  traj->set_start_frame_id(40);
  for (int i = 0; i < 9; ++i) traj->add_positions(0.01f * i);
  return t;
}

inline v1::Health SampleHealth() {
  v1::Health h;
  h.set_schema_version(kSchemaVersion);
  h.set_source("capture@host-a");
  h.set_wall_ns(1700000000000000000);
  auto* c = h.add_cameras();
  c->set_id("cam0");
  c->set_up(true);
  c->set_fps(30.0);
  c->set_drops(2);
  c->set_background_age_s(12.5);
  auto* s = h.add_stages();
  s->set_stage("capture");
  s->set_received(100);
  (*s->mutable_extra())["contours"] = 99;
  return h;
}

inline v1::ControlRequest SampleControlRequest() {
  v1::ControlRequest r;
  r.set_schema_version(kSchemaVersion);
  r.set_token("secret");
  r.set_request_id(7);
  r.mutable_set_exposure()->set_camera_id("cam0");
  r.mutable_set_exposure()->set_exposure_us(5000);
  return r;
}

inline v1::ControlReply SampleControlReply() {
  v1::ControlReply r;
  r.set_schema_version(kSchemaVersion);
  r.set_request_id(7);
  r.set_ok(true);
  *r.mutable_cameras()->add_cameras() = SampleCameraInfo(0);
  r.mutable_cameras()->add_health()->set_id("cam0");
  return r;
}

inline v1::RecordingIndex SampleRecordingIndex() {
  v1::RecordingIndex idx;
  idx.set_schema_version(kSchemaVersion);
  for (int i = 0; i < 3; ++i) {
    auto* e = idx.add_entries();
    e->set_topic("mesh");
    e->set_frame_id(i);
    e->set_chunk_file("chunks/000001.bin");
    e->set_offset(1000 * i);
    e->set_size(1000);
    e->set_crc32(0xDEADBEEF);
    e->set_wall_ns(1700000000000000000 + i);
  }
  return idx;
}

}  // namespace hullcast::proto::testing
