// Indexed triangle mesh with typed ids and optional per-vertex attributes.
// File I/O lives in mesh_io.h (kept out of the mesh type, as in Draco).
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/ids.h"

namespace hullcast {

using Rgb8 = std::array<uint8_t, 3>;
using Triangle = std::array<VertexId, 3>;  // counter-clockwise seen from outside

struct TriangleMesh {
  std::vector<Eigen::Vector3d> positions;  // indexed by VertexId
  std::vector<Triangle> faces;             // indexed by FaceId
  // Optional per-vertex attributes: empty, or one entry per vertex.
  std::vector<Rgb8> colors;
  std::vector<Eigen::Vector3d> normals;
  std::map<std::string, std::vector<int32_t>> int_attributes;  // e.g. "part", "segment"

  size_t num_vertices() const { return positions.size(); }
  size_t num_faces() const { return faces.size(); }
  bool has_colors() const { return !colors.empty(); }
  bool has_normals() const { return !normals.empty(); }

  VertexId AddVertex(const Eigen::Vector3d& p) {
    positions.push_back(p);
    return VertexId(static_cast<uint32_t>(positions.size() - 1));
  }
  FaceId AddFace(VertexId a, VertexId b, VertexId c) {
    faces.push_back({a, b, c});
    return FaceId(static_cast<uint32_t>(faces.size() - 1));
  }
  const Eigen::Vector3d& position(VertexId v) const { return positions[v.value]; }
  Eigen::Vector3d& position(VertexId v) { return positions[v.value]; }
  const Triangle& face(FaceId f) const { return faces[f.value]; }

  // True when every attribute array is empty or has one entry per vertex and
  // every face index is in range.
  bool IsConsistent() const;
  // Area-weighted vertex normals (unit), stored in `normals`.
  void ComputeVertexNormals();
  double SurfaceArea() const;
  // Signed volume by the divergence theorem (positive for outward-oriented closed meshes).
  double SignedVolume() const;
  double AverageEdgeLength() const;
};

// Topology report (acceptance of issue 2): closed = no boundary edges and at least
// one face; manifold = no edge with three or more faces, every vertex's star is a
// single fan, and no degenerate/invalid faces (boundary edges allowed: an open
// disc is manifold); oriented = every two-face edge is traversed in opposite
// directions. A watertight reconstruction is closed && manifold && oriented.
struct TopologyReport {
  size_t vertices = 0;
  size_t faces = 0;
  size_t edges = 0;
  size_t boundary_edges = 0;       // one incident face
  size_t non_manifold_edges = 0;   // three or more incident faces
  size_t inconsistent_edges = 0;   // two faces traversing the edge the same way
  size_t non_manifold_vertices = 0;
  size_t degenerate_faces = 0;     // repeated vertex index
  // Faces with an index >= vertices. Invalid and degenerate faces are counted and
  // otherwise left out of edges, components, fans and the Euler characteristic.
  size_t invalid_faces = 0;
  size_t unreferenced_vertices = 0;
  size_t components = 0;           // connected by shared edges, over referenced vertices
  long euler_characteristic = 0;   // V - E + F over referenced vertices
  bool closed = false;
  bool manifold = false;           // also false when there are degenerate or invalid faces
  bool oriented = false;
  std::string ToString() const;
};

TopologyReport AnalyzeTopology(const TriangleMesh& mesh);

}  // namespace hullcast
