// Test helpers shared by the server tests and bench: a closed, coloured,
// person-sized mesh (an ellipsoid "body", about 3k vertices, close to a
// visual hull of the simulated room at 640x480) that moves with the frame
// index, wrapped as a MeshFrame with plausible per-stage timestamps.
#pragma once

#include <cmath>
#include <cstdint>

#include "core/clock.h"
#include "core/mesh.h"
#include "proto/convert.h"

namespace hullcast::server::testing {

inline TriangleMesh SyntheticBody(int64_t frame, int rings = 50, int segments = 60) {
  TriangleMesh mesh;
  const double kPi = 3.14159265358979323846;
  const double sway = 0.3 * std::sin(frame * 0.05);
  auto add = [&](double theta, double phi) {
    const double r = 0.25 * (1.0 + 0.1 * std::sin(3 * phi + frame * 0.1));
    const Eigen::Vector3d p(sway + r * std::sin(theta) * std::cos(phi), r * std::sin(theta) * std::sin(phi) * 0.7,
                            0.9 + 0.85 * std::cos(theta));
    mesh.AddVertex(p);
    const double h = p.z() / 1.8;
    mesh.colors.push_back({static_cast<uint8_t>(60 + 190 * h), static_cast<uint8_t>(120), static_cast<uint8_t>(220 - 160 * h)});
  };
  add(0, 0);  // north pole
  for (int i = 1; i < rings; ++i)
    for (int j = 0; j < segments; ++j) add(kPi * i / rings, 2 * kPi * j / segments);
  add(kPi, 0);  // south pole
  const uint32_t south = static_cast<uint32_t>(mesh.num_vertices() - 1);
  auto ring = [&](int i, int j) { return VertexId(1 + (i - 1) * segments + (j % segments)); };
  for (int j = 0; j < segments; ++j) mesh.AddFace(VertexId(0), ring(1, j), ring(1, j + 1));
  for (int i = 1; i + 1 < rings; ++i)
    for (int j = 0; j < segments; ++j) {
      mesh.AddFace(ring(i, j), ring(i + 1, j), ring(i + 1, j + 1));
      mesh.AddFace(ring(i, j), ring(i + 1, j + 1), ring(i, j + 1));
    }
  for (int j = 0; j < segments; ++j) mesh.AddFace(ring(rings - 1, j), VertexId(south), ring(rings - 1, j + 1));
  return mesh;
}

// A RAW MeshFrame of SyntheticBody(frame_id) whose stage timestamps end at
// `published_wall_ns` (trigger 30 ms before, as a fast live pipeline).
inline proto::v1::MeshFrame SyntheticMeshFrame(uint64_t frame_id, int64_t published_wall_ns, const TriangleMesh& mesh) {
  proto::v1::MeshFrame f;
  f.set_schema_version(proto::kSchemaVersion);
  f.set_frame_id(frame_id);
  proto::MeshToProto(mesh, &f);
  auto* t = f.mutable_times();
  t->set_trigger_wall_ns(published_wall_ns - 30'000'000);
  t->set_capture_wall_ns(published_wall_ns - 22'000'000);
  t->set_assembled_wall_ns(published_wall_ns - 18'000'000);
  t->set_recon_start_wall_ns(published_wall_ns - 17'000'000);
  t->set_recon_end_wall_ns(published_wall_ns - 1'000'000);
  t->set_published_wall_ns(published_wall_ns);
  f.mutable_stats()->set_closed(true);
  f.mutable_stats()->set_manifold(true);
  f.mutable_stats()->set_camera_count(8);
  return f;
}

}  // namespace hullcast::server::testing
