// Tests for TriangleMesh geometry and AnalyzeTopology on constructed meshes,
// plus a randomised cross-check against a slow reference built on std::map.
#include "core/mesh.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <numbers>
#include <random>
#include <set>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

namespace hullcast {
namespace {

VertexId V(uint32_t i) { return VertexId(i); }

void AddQuad(TriangleMesh& m, uint32_t a, uint32_t b, uint32_t c, uint32_t d) {
  m.AddFace(V(a), V(b), V(c));
  m.AddFace(V(a), V(c), V(d));
}

// Unit cube, outward counter-clockwise faces; vertex index = x + 2y + 4z.
TriangleMesh Cube() {
  TriangleMesh m;
  for (int i = 0; i < 8; ++i) m.AddVertex(Eigen::Vector3d(i & 1, (i >> 1) & 1, (i >> 2) & 1));
  AddQuad(m, 0, 2, 3, 1);  // z = 0
  AddQuad(m, 4, 5, 7, 6);  // z = 1
  AddQuad(m, 0, 1, 5, 4);  // y = 0
  AddQuad(m, 2, 6, 7, 3);  // y = 1
  AddQuad(m, 0, 4, 6, 2);  // x = 0
  AddQuad(m, 1, 3, 7, 5);  // x = 1
  return m;
}

// Tetrahedron (o, o+x, o+y, o+z) appended to m, outward oriented.
void AddTetrahedron(TriangleMesh& m, const Eigen::Vector3d& o, int shared_first = -1) {
  const uint32_t a = shared_first >= 0 ? static_cast<uint32_t>(shared_first) : m.AddVertex(o).value;
  const uint32_t b = m.AddVertex(o + Eigen::Vector3d::UnitX()).value;
  const uint32_t c = m.AddVertex(o + Eigen::Vector3d::UnitY()).value;
  const uint32_t d = m.AddVertex(o + Eigen::Vector3d::UnitZ()).value;
  m.AddFace(V(a), V(c), V(b));
  m.AddFace(V(a), V(b), V(d));
  m.AddFace(V(a), V(d), V(c));
  m.AddFace(V(b), V(c), V(d));
}

// Torus with n x m quads (2nm faces), outward oriented.
TriangleMesh Torus(int n, int m, double R = 2.0, double r = 0.5) {
  TriangleMesh mesh;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < m; ++j) {
      const double u = 2 * std::numbers::pi * i / n;
      const double v = 2 * std::numbers::pi * j / m;
      mesh.AddVertex({(R + r * std::cos(v)) * std::cos(u), (R + r * std::cos(v)) * std::sin(u), r * std::sin(v)});
    }
  }
  const auto id = [n, m](int i, int j) { return static_cast<uint32_t>(((i + n) % n) * m + (j + m) % m); };
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < m; ++j) AddQuad(mesh, id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
  }
  return mesh;
}

TriangleMesh Octahedron() {
  TriangleMesh m;
  m.AddVertex({1, 0, 0});   // 0
  m.AddVertex({-1, 0, 0});  // 1
  m.AddVertex({0, 1, 0});   // 2
  m.AddVertex({0, -1, 0});  // 3
  m.AddVertex({0, 0, 1});   // 4
  m.AddVertex({0, 0, -1});  // 5
  const int f[8][3] = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4}, {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  for (const auto& t : f) m.AddFace(V(t[0]), V(t[1]), V(t[2]));
  return m;
}

TEST(MeshGeometry, CubeAreaVolumeEdges) {
  TriangleMesh cube = Cube();
  EXPECT_TRUE(cube.IsConsistent());
  EXPECT_NEAR(cube.SurfaceArea(), 6.0, 1e-12);
  EXPECT_NEAR(cube.SignedVolume(), 1.0, 1e-12);
  EXPECT_NEAR(cube.AverageEdgeLength(), (2.0 + std::sqrt(2.0)) / 3.0, 1e-12);
  // Reversing every face flips the sign of the volume.
  for (Triangle& t : cube.faces) std::swap(t[1], t[2]);
  EXPECT_NEAR(cube.SignedVolume(), -1.0, 1e-12);
}

TEST(MeshGeometry, VolumeIndependentOfTranslation) {
  TriangleMesh cube = Cube();
  for (auto& p : cube.positions) p += Eigen::Vector3d(1e6, -2e6, 3e6);
  EXPECT_NEAR(cube.SignedVolume(), 1.0, 1e-6);
}

TEST(MeshGeometry, TorusVolumeAndArea) {
  const double R = 2.0, r = 0.5;
  const TriangleMesh torus = Torus(200, 100, R, r);
  const double pi2 = std::numbers::pi * std::numbers::pi;
  EXPECT_NEAR(torus.SignedVolume(), 2 * pi2 * R * r * r, 0.01 * 2 * pi2 * R * r * r);
  EXPECT_NEAR(torus.SurfaceArea(), 4 * pi2 * R * r, 0.01 * 4 * pi2 * R * r);
}

TEST(MeshGeometry, OctahedronNormalsPointOutwards) {
  TriangleMesh m = Octahedron();
  m.ComputeVertexNormals();
  ASSERT_EQ(m.normals.size(), 6u);
  for (size_t i = 0; i < 6; ++i) {
    EXPECT_NEAR((m.normals[i] - m.positions[i]).norm(), 0.0, 1e-12) << "vertex " << i;
  }
  EXPECT_TRUE(m.IsConsistent());
}

TEST(MeshGeometry, NormalsAreAreaWeighted) {
  // Vertex 0 is shared by a large triangle in the z=0 plane and a small one in the
  // x=0 plane; its normal must lean towards the large face by the area ratio.
  TriangleMesh m;
  m.AddVertex({0, 0, 0});
  m.AddVertex({4, 0, 0});
  m.AddVertex({0, 4, 0});
  m.AddVertex({0, 1, 0});
  m.AddVertex({0, 0, 1});
  m.AddVertex({7, 7, 7});  // isolated: keeps a zero normal
  m.AddFace(V(0), V(1), V(2));  // area 8, normal +z
  m.AddFace(V(0), V(3), V(4));  // area 0.5, normal +x
  m.ComputeVertexNormals();
  const Eigen::Vector3d expected = Eigen::Vector3d(0.5, 0, 8).normalized();
  EXPECT_NEAR((m.normals[0] - expected).norm(), 0.0, 1e-12);
  EXPECT_NEAR((m.normals[1] - Eigen::Vector3d::UnitZ()).norm(), 0.0, 1e-12);
  EXPECT_EQ(m.normals[5], Eigen::Vector3d::Zero());
}

TEST(MeshGeometry, IsConsistentChecksAttributesAndIndices) {
  TriangleMesh m = Cube();
  EXPECT_TRUE(m.IsConsistent());
  m.colors.resize(7);
  EXPECT_FALSE(m.IsConsistent());
  m.colors.resize(8);
  EXPECT_TRUE(m.IsConsistent());
  m.normals.resize(9);
  EXPECT_FALSE(m.IsConsistent());
  m.normals.clear();
  m.int_attributes["part"] = std::vector<int32_t>(8, 1);
  m.int_attributes["empty"] = {};
  EXPECT_TRUE(m.IsConsistent());
  m.int_attributes["segment"] = std::vector<int32_t>(3, 1);
  EXPECT_FALSE(m.IsConsistent());
  m.int_attributes.erase("segment");
  m.AddFace(V(0), V(1), V(8));
  EXPECT_FALSE(m.IsConsistent());
}

TEST(MeshGeometry, EmptyMesh) {
  TriangleMesh m;
  EXPECT_TRUE(m.IsConsistent());
  EXPECT_EQ(m.SurfaceArea(), 0.0);
  EXPECT_EQ(m.SignedVolume(), 0.0);
  EXPECT_EQ(m.AverageEdgeLength(), 0.0);
  const TopologyReport r = AnalyzeTopology(m);
  EXPECT_EQ(r.edges, 0u);
  EXPECT_EQ(r.components, 0u);
  EXPECT_FALSE(r.closed);  // closed needs at least one face
  EXPECT_TRUE(r.manifold);
  EXPECT_TRUE(r.oriented);
}

TEST(Topology, Cube) {
  const TopologyReport r = AnalyzeTopology(Cube());
  EXPECT_EQ(r.vertices, 8u);
  EXPECT_EQ(r.faces, 12u);
  EXPECT_EQ(r.edges, 18u);
  EXPECT_EQ(r.boundary_edges, 0u);
  EXPECT_EQ(r.non_manifold_edges, 0u);
  EXPECT_EQ(r.inconsistent_edges, 0u);
  EXPECT_EQ(r.non_manifold_vertices, 0u);
  EXPECT_EQ(r.degenerate_faces, 0u);
  EXPECT_EQ(r.unreferenced_vertices, 0u);
  EXPECT_EQ(r.components, 1u);
  EXPECT_EQ(r.euler_characteristic, 2);
  EXPECT_TRUE(r.closed);
  EXPECT_TRUE(r.manifold);
  EXPECT_TRUE(r.oriented);
  EXPECT_NE(r.ToString().find("closed, manifold, oriented"), std::string::npos) << r.ToString();
}

TEST(Topology, TwoDisjointTetrahedra) {
  TriangleMesh m;
  AddTetrahedron(m, {0, 0, 0});
  AddTetrahedron(m, {5, 0, 0});
  const TopologyReport r = AnalyzeTopology(m);
  EXPECT_EQ(r.components, 2u);
  EXPECT_EQ(r.euler_characteristic, 4);
  EXPECT_EQ(r.edges, 12u);
  EXPECT_TRUE(r.closed);
  EXPECT_TRUE(r.manifold);
  EXPECT_TRUE(r.oriented);
  EXPECT_NEAR(m.SignedVolume(), 2.0 / 6.0, 1e-12);
}

TEST(Topology, OpenBoxHasBoundary) {
  TriangleMesh m = Cube();
  m.faces.erase(m.faces.begin() + 2, m.faces.begin() + 4);  // remove the z = 1 quad
  const TopologyReport r = AnalyzeTopology(m);
  EXPECT_EQ(r.boundary_edges, 4u);
  EXPECT_EQ(r.edges, 17u);
  EXPECT_EQ(r.euler_characteristic, 1);  // a disc
  EXPECT_FALSE(r.closed);
  EXPECT_TRUE(r.manifold);
  EXPECT_TRUE(r.oriented);
  EXPECT_EQ(r.components, 1u);
}

TEST(Topology, FinIsNonManifoldEdge) {
  TriangleMesh m;
  for (int i = 0; i < 5; ++i) m.AddVertex(Eigen::Vector3d(i, i * i, 1.0 / (i + 1)));
  m.AddFace(V(0), V(1), V(2));
  m.AddFace(V(1), V(0), V(3));
  m.AddFace(V(0), V(1), V(4));
  const TopologyReport r = AnalyzeTopology(m);
  EXPECT_EQ(r.non_manifold_edges, 1u);
  EXPECT_EQ(r.boundary_edges, 6u);
  EXPECT_EQ(r.edges, 7u);
  EXPECT_EQ(r.non_manifold_vertices, 0u);  // the three faces at 0 and 1 are joined by the fin edge
  EXPECT_EQ(r.components, 1u);
  EXPECT_FALSE(r.manifold);
  EXPECT_FALSE(r.closed);
}

TEST(Topology, TetrahedraSharingOneVertex) {
  TriangleMesh m;
  AddTetrahedron(m, {0, 0, 0});
  AddTetrahedron(m, {0, 0, 0}, /*shared_first=*/0);
  // The copies overlap in space; only their connectivity matters here.
  const TopologyReport r = AnalyzeTopology(m);
  EXPECT_EQ(r.vertices, 7u);
  EXPECT_EQ(r.non_manifold_vertices, 1u);
  EXPECT_EQ(r.non_manifold_edges, 0u);
  EXPECT_EQ(r.components, 2u);  // connected through a vertex only, not an edge
  EXPECT_EQ(r.euler_characteristic, 7 - 12 + 8);
  EXPECT_TRUE(r.closed);
  EXPECT_FALSE(r.manifold);
  EXPECT_TRUE(r.oriented);
}

TEST(Topology, BowtieIsNonManifoldVertex) {
  TriangleMesh m;
  m.AddVertex({0, 0, 0});
  m.AddVertex({1, 0, 0});
  m.AddVertex({1, 1, 0});
  m.AddVertex({-1, 0, 0});
  m.AddVertex({-1, -1, 0});
  m.AddFace(V(0), V(1), V(2));
  m.AddFace(V(0), V(3), V(4));
  const TopologyReport r = AnalyzeTopology(m);
  EXPECT_EQ(r.non_manifold_vertices, 1u);
  EXPECT_EQ(r.boundary_edges, 6u);
  EXPECT_FALSE(r.manifold);
}

TEST(Topology, FlippedFaceIsInconsistent) {
  TriangleMesh m = Cube();
  std::swap(m.faces[5][1], m.faces[5][2]);
  const TopologyReport r = AnalyzeTopology(m);
  EXPECT_EQ(r.inconsistent_edges, 3u);
  EXPECT_FALSE(r.oriented);
  EXPECT_TRUE(r.closed);
  EXPECT_TRUE(r.manifold);
  EXPECT_EQ(r.euler_characteristic, 2);
}

TEST(Topology, TorusHasEulerZero) {
  const TopologyReport r = AnalyzeTopology(Torus(12, 8));
  EXPECT_EQ(r.euler_characteristic, 0);
  EXPECT_EQ(r.faces, 2u * 12 * 8);
  EXPECT_EQ(r.edges, 3u * 12 * 8);
  EXPECT_EQ(r.components, 1u);
  EXPECT_TRUE(r.closed);
  EXPECT_TRUE(r.manifold);
  EXPECT_TRUE(r.oriented);
}

TEST(Topology, DegenerateInvalidAndUnreferenced) {
  TriangleMesh m = Cube();
  m.AddVertex({9, 9, 9});                 // 8: unreferenced
  m.AddVertex({8, 8, 8});                 // 9: only in a degenerate face
  m.AddFace(V(9), V(9), V(0));            // degenerate
  m.AddFace(V(0), V(1), V(100));          // invalid index
  const TopologyReport r = AnalyzeTopology(m);
  EXPECT_EQ(r.degenerate_faces, 1u);
  EXPECT_EQ(r.invalid_faces, 1u);
  EXPECT_EQ(r.unreferenced_vertices, 1u);
  EXPECT_EQ(r.euler_characteristic, 2);  // bad faces and their lone vertices are left out
  EXPECT_EQ(r.edges, 18u);
  EXPECT_TRUE(r.closed);
  EXPECT_FALSE(r.manifold);
  EXPECT_EQ(r.components, 1u);
}

// ---- Randomised cross-check against a slow, obviously-correct reference. ----

struct ReferenceCounts {
  size_t edges = 0, boundary = 0, non_manifold = 0, inconsistent = 0, nm_vertices = 0, components = 0;
  long chi = 0;
};

ReferenceCounts Reference(const TriangleMesh& m) {
  ReferenceCounts c;
  std::vector<size_t> good;
  for (size_t f = 0; f < m.faces.size(); ++f) {
    const Triangle& t = m.faces[f];
    if (t[0] != t[1] && t[1] != t[2] && t[0] != t[2]) good.push_back(f);
  }
  // edge -> list of (face, forward)
  std::map<std::pair<uint32_t, uint32_t>, std::vector<std::pair<size_t, bool>>> edges;
  std::set<uint32_t> verts;
  for (size_t f : good) {
    for (int i = 0; i < 3; ++i) {
      const uint32_t a = m.faces[f][i].value, b = m.faces[f][(i + 1) % 3].value;
      edges[{std::min(a, b), std::max(a, b)}].push_back({f, a < b});
      verts.insert(a);
    }
  }
  c.edges = edges.size();
  std::vector<size_t> comp(m.faces.size());
  for (size_t i = 0; i < comp.size(); ++i) comp[i] = i;
  const auto relabel = [&comp](size_t from, size_t to) {
    for (auto& x : comp)
      if (x == from) x = to;
  };
  for (const auto& [e, inc] : edges) {
    if (inc.size() == 1) ++c.boundary;
    if (inc.size() >= 3) ++c.non_manifold;
    if (inc.size() == 2 && inc[0].second == inc[1].second) ++c.inconsistent;
    for (const auto& [f, fw] : inc) relabel(comp[f], comp[inc[0].first]);
  }
  std::set<size_t> roots;
  for (size_t f : good) roots.insert(comp[f]);
  c.components = roots.size();
  c.chi = static_cast<long>(verts.size()) - static_cast<long>(c.edges) + static_cast<long>(good.size());
  // Fans: for each vertex, flood fill its incident faces through edges at it.
  for (uint32_t v : verts) {
    std::vector<size_t> star;
    for (size_t f : good) {
      const Triangle& t = m.faces[f];
      if (t[0].value == v || t[1].value == v || t[2].value == v) star.push_back(f);
    }
    std::vector<bool> seen(star.size(), false);
    size_t fans = 0;
    for (size_t s = 0; s < star.size(); ++s) {
      if (seen[s]) continue;
      ++fans;
      std::vector<size_t> stack{s};
      seen[s] = true;
      while (!stack.empty()) {
        const size_t x = stack.back();
        stack.pop_back();
        for (size_t y = 0; y < star.size(); ++y) {
          if (seen[y]) continue;
          // Share an edge at v: another common vertex besides v.
          int common = 0;
          for (VertexId a : m.faces[star[x]])
            for (VertexId b : m.faces[star[y]])
              if (a == b && a.value != v) ++common;
          if (common > 0) {
            seen[y] = true;
            stack.push_back(y);
          }
        }
      }
    }
    if (fans > 1) ++c.nm_vertices;
  }
  return c;
}

TEST(Topology, MatchesReferenceOnRandomMeshes) {
  std::mt19937 rng(12345);
  for (int trial = 0; trial < 300; ++trial) {
    TriangleMesh m;
    const int nv = 3 + static_cast<int>(rng() % 12);
    for (int i = 0; i < nv; ++i) m.AddVertex(Eigen::Vector3d(i, 0, 0));
    const int nf = static_cast<int>(rng() % 30);
    std::uniform_int_distribution<uint32_t> pick(0, nv - 1);
    for (int f = 0; f < nf; ++f) m.AddFace(V(pick(rng)), V(pick(rng)), V(pick(rng)));
    const TopologyReport r = AnalyzeTopology(m);
    const ReferenceCounts c = Reference(m);
    SCOPED_TRACE("trial " + std::to_string(trial) + ": " + r.ToString());
    EXPECT_EQ(r.edges, c.edges);
    EXPECT_EQ(r.boundary_edges, c.boundary);
    EXPECT_EQ(r.non_manifold_edges, c.non_manifold);
    EXPECT_EQ(r.inconsistent_edges, c.inconsistent);
    EXPECT_EQ(r.non_manifold_vertices, c.nm_vertices);
    EXPECT_EQ(r.components, c.components);
    EXPECT_EQ(r.euler_characteristic, c.chi);
  }
}

TEST(Topology, TenThousandFacesIsFast) {
  const TriangleMesh torus = Torus(100, 50);  // 10,000 faces, 5,000 vertices
  ASSERT_EQ(torus.num_faces(), 10000u);
  double best_ms = 1e9;
  size_t sink = 0;
  for (int rep = 0; rep < 50; ++rep) {
    const auto t0 = std::chrono::steady_clock::now();
    const TopologyReport r = AnalyzeTopology(torus);
    const auto t1 = std::chrono::steady_clock::now();
    sink += r.edges;
    best_ms = std::min(best_ms, std::chrono::duration<double, std::milli>(t1 - t0).count());
  }
  EXPECT_EQ(sink, 50u * 15000u);
  std::printf("AnalyzeTopology on 10k faces: best of 50 = %.3f ms\n", best_ms);
#ifdef NDEBUG
  // Target is well under 1 ms; the bound is loose because CI cores are shared,
  // but still catches a quadratic or node-based implementation.
  EXPECT_LT(best_ms, 3.0);
#endif
}

}  // namespace
}  // namespace hullcast
