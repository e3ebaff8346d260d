// TriangleMesh geometry helpers and the topology report (issue 2).
//
// AnalyzeTopology runs on every reconstructed frame, so it avoids node-based
// containers: undirected edges are found by a counting sort of the half-edges
// on their smaller endpoint (O(V + F)) followed by a tiny sort of each bucket on
// the larger endpoint (buckets hold ~3 entries on a typical mesh). Connectivity
// (components, vertex fans) uses flat union-find arrays.
#include "core/mesh.h"

#include <algorithm>
#include <numeric>
#include <sstream>

#include <Eigen/Geometry>  // cross()

namespace hullcast {
namespace {

// True when the face has an out-of-range index.
bool FaceOutOfRange(const Triangle& t, size_t num_vertices) {
  return t[0].value >= num_vertices || t[1].value >= num_vertices || t[2].value >= num_vertices;
}

bool FaceRepeatsVertex(const Triangle& t) {
  return t[0] == t[1] || t[1] == t[2] || t[0] == t[2];
}

// Flat union-find with path halving; the larger root index is linked under the
// smaller (deterministic, and one array instead of two keeps the first call on a
// new mesh size cheap: it is dominated by page faults on fresh allocations).
class DisjointSets {
 public:
  explicit DisjointSets(size_t n) : parent_(n) { std::iota(parent_.begin(), parent_.end(), uint32_t{0}); }
  uint32_t Find(uint32_t x) {
    while (parent_[x] != x) {
      parent_[x] = parent_[parent_[x]];
      x = parent_[x];
    }
    return x;
  }
  void Union(uint32_t a, uint32_t b) {
    a = Find(a);
    b = Find(b);
    if (a == b) return;
    if (a > b) std::swap(a, b);
    parent_[b] = a;
  }
  bool IsRoot(uint32_t x) const { return parent_[x] == x; }

 private:
  std::vector<uint32_t> parent_;
};

// One half-edge, filed in the bucket of its smaller endpoint.
// Everything the edge pass needs is packed in the entry, so it never goes back
// to the face array (random access on large meshes).
struct HalfEdgeEntry {
  uint32_t hi;    // larger endpoint
  uint32_t code;  // bit 31: runs lo -> hi; bits 0..30: 3 * face + i, the half-edge face[i] -> face[(i + 1) % 3]

  static constexpr uint32_t kForward = 0x80000000u;
  bool forward() const { return (code & kForward) != 0; }
  uint32_t face() const { return (code & ~kForward) / 3; }
  // Corner (3 * face + slot) of the smaller and of the larger endpoint.
  uint32_t lo_corner() const {
    const uint32_t c = code & ~kForward;
    return forward() ? c : NextCorner(c);
  }
  uint32_t hi_corner() const {
    const uint32_t c = code & ~kForward;
    return forward() ? NextCorner(c) : c;
  }
  static uint32_t NextCorner(uint32_t c) { return c % 3 == 2 ? c - 2 : c + 1; }
};

constexpr size_t kMaxAnalysedFaces = 0x7fffffffu / 3;

}  // namespace

bool TriangleMesh::IsConsistent() const {
  const size_t n = positions.size();
  if (!colors.empty() && colors.size() != n) return false;
  if (!normals.empty() && normals.size() != n) return false;
  for (const auto& [name, values] : int_attributes) {
    if (!values.empty() && values.size() != n) return false;
  }
  for (const Triangle& t : faces) {
    if (FaceOutOfRange(t, n)) return false;
  }
  return true;
}

void TriangleMesh::ComputeVertexNormals() {
  // The unnormalised cross product of two edges is twice the face area times the
  // unit face normal, so summing it weights each face by its area.
  normals.assign(positions.size(), Eigen::Vector3d::Zero());
  for (const Triangle& t : faces) {
    if (FaceOutOfRange(t, positions.size())) continue;
    const Eigen::Vector3d& a = positions[t[0].value];
    const Eigen::Vector3d& b = positions[t[1].value];
    const Eigen::Vector3d& c = positions[t[2].value];
    const Eigen::Vector3d n = (b - a).cross(c - a);
    normals[t[0].value] += n;
    normals[t[1].value] += n;
    normals[t[2].value] += n;
  }
  // Vertices without a face of non-zero area keep a zero normal: there is no
  // direction to give them, and a zero vector is easy to test for.
  for (Eigen::Vector3d& n : normals) {
    const double len = n.norm();
    if (len > 0.0) n /= len;
  }
}

double TriangleMesh::SurfaceArea() const {
  double area = 0.0;
  for (const Triangle& t : faces) {
    if (FaceOutOfRange(t, positions.size())) continue;
    const Eigen::Vector3d& a = positions[t[0].value];
    area += 0.5 * (positions[t[1].value] - a).cross(positions[t[2].value] - a).norm();
  }
  return area;
}

double TriangleMesh::SignedVolume() const {
  // Divergence theorem: sum of signed tetrahedra (origin, a, b, c). Translating
  // by the first vertex keeps the terms small and the sum accurate for meshes far
  // from the origin (the result does not depend on the apex for closed meshes).
  if (positions.empty()) return 0.0;
  const Eigen::Vector3d o = positions.front();
  double six_volume = 0.0;
  for (const Triangle& t : faces) {
    if (FaceOutOfRange(t, positions.size())) continue;
    const Eigen::Vector3d a = positions[t[0].value] - o;
    const Eigen::Vector3d b = positions[t[1].value] - o;
    const Eigen::Vector3d c = positions[t[2].value] - o;
    six_volume += a.dot(b.cross(c));
  }
  return six_volume / 6.0;
}

double TriangleMesh::AverageEdgeLength() const {
  // Mean over face edges: an interior edge is counted once per incident face, so
  // on a closed manifold (the reconstruction output) this equals the mean over
  // unique edges without the cost of finding them.
  double sum = 0.0;
  size_t count = 0;
  for (const Triangle& t : faces) {
    if (FaceOutOfRange(t, positions.size())) continue;
    for (int i = 0; i < 3; ++i) {
      sum += (positions[t[(i + 1) % 3].value] - positions[t[i].value]).norm();
    }
    count += 3;
  }
  return count == 0 ? 0.0 : sum / static_cast<double>(count);
}

std::string TopologyReport::ToString() const {
  std::ostringstream out;
  out << "V=" << vertices << " F=" << faces << " E=" << edges << " chi=" << euler_characteristic
      << " components=" << components << " boundary_edges=" << boundary_edges
      << " non_manifold_edges=" << non_manifold_edges << " inconsistent_edges=" << inconsistent_edges
      << " non_manifold_vertices=" << non_manifold_vertices << " degenerate_faces=" << degenerate_faces
      << " invalid_faces=" << invalid_faces << " unreferenced_vertices=" << unreferenced_vertices << " ["
      << (closed ? "closed" : "open") << ", " << (manifold ? "manifold" : "non-manifold") << ", "
      << (oriented ? "oriented" : "not oriented") << "]";
  return out.str();
}

TopologyReport AnalyzeTopology(const TriangleMesh& mesh) {
  TopologyReport r;
  const size_t nv = mesh.num_vertices();
  const size_t nf = mesh.num_faces();
  r.vertices = nv;
  r.faces = nf;

  // Faces that take part in the edge analysis: in range and with three distinct
  // vertices. Invalid and degenerate faces are counted and otherwise ignored, so a
  // single bad face cannot make the rest of the report meaningless.
  std::vector<uint8_t> face_ok(nf, 0);
  constexpr uint8_t kUsed = 1;      // referenced by any in-range face
  constexpr uint8_t kUsedGood = 2;  // referenced by a face that is analysed
  std::vector<uint8_t> used(nv, 0);
  std::vector<uint32_t> bucket_start(nv + 1, 0);
  size_t good_faces = 0;
  for (size_t f = 0; f < nf; ++f) {
    const Triangle& t = mesh.faces[f];
    // Corners are packed in 31 bits; faces beyond that (over 715 million) are
    // reported as invalid rather than analysed wrongly.
    if (FaceOutOfRange(t, nv) || f >= kMaxAnalysedFaces) {
      ++r.invalid_faces;
      for (VertexId v : t) {
        if (v.value < nv) used[v.value] |= kUsed;
      }
      continue;
    }
    for (VertexId v : t) used[v.value] |= kUsed;
    if (FaceRepeatsVertex(t)) {
      ++r.degenerate_faces;
      continue;
    }
    face_ok[f] = 1;
    ++good_faces;
    for (int i = 0; i < 3; ++i) {
      used[t[i].value] |= kUsedGood;
      const uint32_t u = t[i].value;
      const uint32_t w = t[(i + 1) % 3].value;
      ++bucket_start[std::min(u, w) + 1];
    }
  }
  size_t referenced_good = 0;
  for (size_t v = 0; v < nv; ++v) {
    if (!used[v]) ++r.unreferenced_vertices;
    if (used[v] & kUsedGood) ++referenced_good;
  }

  // Counting sort of half-edges by smaller endpoint.
  std::partial_sum(bucket_start.begin(), bucket_start.end(), bucket_start.begin());
  std::vector<HalfEdgeEntry> entries(bucket_start[nv]);
  std::vector<uint32_t> fill(bucket_start.begin(), bucket_start.end() - 1);  // reused for fans below
  {
    for (size_t f = 0; f < nf; ++f) {
      if (!face_ok[f]) continue;
      const Triangle& t = mesh.faces[f];
      for (int i = 0; i < 3; ++i) {
        const uint32_t u = t[i].value;
        const uint32_t w = t[(i + 1) % 3].value;
        const uint32_t lo = std::min(u, w);
        const uint32_t code = static_cast<uint32_t>(3 * f + i) | (u < w ? HalfEdgeEntry::kForward : 0u);
        entries[fill[lo]++] = {std::max(u, w), code};
      }
    }
  }

  // Union-find over faces (components) and over corners (vertex fans): two
  // corners of the same vertex are in one fan when their faces share an edge
  // incident to that vertex.
  DisjointSets face_sets(nf);
  DisjointSets corner_sets(3 * nf);
  const auto by_hi = [](const HalfEdgeEntry& a, const HalfEdgeEntry& b) { return a.hi < b.hi; };

  for (uint32_t lo = 0; lo < nv; ++lo) {
    HalfEdgeEntry* begin = entries.data() + bucket_start[lo];
    HalfEdgeEntry* end = entries.data() + bucket_start[lo + 1];
    if (end - begin > 16) {
      std::sort(begin, end, by_hi);  // high-valence vertex: avoid quadratic insertion sort
    } else {
      for (HalfEdgeEntry* p = begin + 1; p < end; ++p) {
        const HalfEdgeEntry e = *p;
        HalfEdgeEntry* q = p;
        while (q > begin && (q - 1)->hi > e.hi) {
          *q = *(q - 1);
          --q;
        }
        *q = e;
      }
    }
    for (HalfEdgeEntry* run = begin; run < end;) {
      HalfEdgeEntry* run_end = run + 1;
      while (run_end < end && run_end->hi == run->hi) ++run_end;
      const size_t incident = static_cast<size_t>(run_end - run);
      ++r.edges;
      if (incident == 1) {
        ++r.boundary_edges;
      } else if (incident >= 3) {
        ++r.non_manifold_edges;
      } else if (run[0].forward() == run[1].forward()) {
        // Two faces are consistently oriented when they traverse the edge in
        // opposite directions.
        ++r.inconsistent_edges;
      }
      const uint32_t f0 = run->face();
      const uint32_t c0_lo = run->lo_corner();
      const uint32_t c0_hi = run->hi_corner();
      for (HalfEdgeEntry* e = run + 1; e < run_end; ++e) {
        face_sets.Union(f0, e->face());
        corner_sets.Union(c0_lo, e->lo_corner());
        corner_sets.Union(c0_hi, e->hi_corner());
      }
      run = run_end;
    }
  }

  // Each corner set holds corners of one vertex, so the number of fans of v is
  // the number of root corners that sit on v.
  std::vector<uint32_t>& fans = fill;
  std::fill(fans.begin(), fans.end(), 0u);
  for (size_t f = 0; f < nf; ++f) {
    if (!face_ok[f]) continue;
    if (face_sets.IsRoot(static_cast<uint32_t>(f))) ++r.components;
    for (uint32_t i = 0; i < 3; ++i) {
      const uint32_t c = static_cast<uint32_t>(3 * f + i);
      if (corner_sets.IsRoot(c)) ++fans[mesh.faces[f][i].value];
    }
  }
  for (size_t v = 0; v < nv; ++v) {
    if (fans[v] > 1) ++r.non_manifold_vertices;
  }

  r.euler_characteristic = static_cast<long>(referenced_good) - static_cast<long>(r.edges) +
                           static_cast<long>(good_faces);
  r.closed = r.boundary_edges == 0 && good_faces > 0;
  r.manifold = r.non_manifold_edges == 0 && r.non_manifold_vertices == 0 && r.degenerate_faces == 0 &&
               r.invalid_faces == 0;
  r.oriented = r.inconsistent_edges == 0;
  return r;
}

}  // namespace hullcast
