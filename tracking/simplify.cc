#include "tracking/simplify.h"

#include <algorithm>
#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <limits>
#include <memory>

namespace hullcast::tracking {

Status SimplifyOptions::Validate() const {
  if (!(target_edge_length > 0.0) || !std::isfinite(target_edge_length)) {
    return InvalidArgumentError("simplify: target_edge_length must be > 0");
  }
  if (!(max_edge_factor >= 1.0)) return InvalidArgumentError("simplify: max_edge_factor must be >= 1");
  if (!(min_normal_cosine > -1.0 && min_normal_cosine < 1.0)) {
    return InvalidArgumentError("simplify: min_normal_cosine must be in (-1, 1)");
  }
  return Status::Ok();
}

Status RemeshOptions::Validate() const {
  if (!(target_edge_length > 0.0) || !std::isfinite(target_edge_length)) {
    return InvalidArgumentError("remesh: target_edge_length must be > 0");
  }
  if (!(split_factor > 1.0) || !std::isfinite(split_factor)) return InvalidArgumentError("remesh: split_factor must be > 1");
  if (!(collapse_factor > 0.0 && collapse_factor < 1.0)) {
    return InvalidArgumentError("remesh: collapse_factor must be in (0, 1)");
  }
  if (!(crowd_factor > 0.0 && crowd_factor <= collapse_factor)) {
    return InvalidArgumentError("remesh: crowd_factor must be in (0, collapse_factor]");
  }
  if (iterations < 1 || iterations > 20) return InvalidArgumentError("remesh: iterations must be in [1, 20]");
  if (!(smoothing >= 0.0 && smoothing <= 1.0)) return InvalidArgumentError("remesh: smoothing must be in [0, 1]");
  if (!(min_normal_cosine > -1.0 && min_normal_cosine < 1.0)) {
    return InvalidArgumentError("remesh: min_normal_cosine must be in (-1, 1)");
  }
  if (!(flip_coplanar_cosine > -1.0 && flip_coplanar_cosine <= 1.0)) {
    return InvalidArgumentError("remesh: flip_coplanar_cosine must be in (-1, 1]");
  }
  return Status::Ok();
}

namespace {

using Face = std::array<uint32_t, 3>;

// The faces around each vertex, all in one pool: a list is a slice of it
// with room to grow, moved to the pool's end (twice the room) when it fills.
// One allocation instead of one vector per vertex (thousands of small heap
// blocks per frame were a fifth of the remeshing), and lists stay near each
// other in memory. Order within a list is kept by every edit.
class FaceFans {
 public:
  struct Span {
    const uint32_t* first;
    const uint32_t* last;
    const uint32_t* begin() const { return first; }
    const uint32_t* end() const { return last; }
    size_t size() const { return static_cast<size_t>(last - first); }
    bool empty() const { return first == last; }
    uint32_t operator[](size_t i) const { return first[i]; }
  };

  // `counts[v]`: faces of v to make room for (plus some slack).
  void Init(const std::vector<uint32_t>& counts) {
    fans_.resize(counts.size());
    size_t total = 0;
    for (size_t v = 0; v < counts.size(); ++v) {
      fans_[v] = {static_cast<uint32_t>(total), 0, counts[v] + kSlack};
      total += counts[v] + kSlack;
    }
    pool_.assign(total, 0);
  }
  // Invalidated by any Push, Reserve or AddVertex.
  Span operator[](uint32_t v) const {
    const Fan& f = fans_[v];
    const uint32_t* b = pool_.data() + f.begin;
    return {b, b + f.size};
  }
  void Push(uint32_t v, uint32_t face) {
    if (fans_[v].size == fans_[v].cap) Reserve(v, fans_[v].size + 1);
    Fan& f = fans_[v];
    pool_[f.begin + f.size++] = face;
  }
  // Room for `n` faces in v's list without a move.
  void Reserve(uint32_t v, uint32_t n) {
    if (fans_[v].cap >= n) return;
    Fan& f = fans_[v];
    const uint32_t cap = std::max(2 * f.cap, n);
    const uint32_t begin = static_cast<uint32_t>(pool_.size());
    pool_.resize(pool_.size() + cap);
    std::copy(pool_.begin() + f.begin, pool_.begin() + f.begin + f.size, pool_.begin() + begin);
    f.begin = begin;
    f.cap = cap;
  }
  // Removes every occurrence of `face`, keeping the order of the others.
  void Remove(uint32_t v, uint32_t face) {
    Fan& f = fans_[v];
    uint32_t* b = pool_.data() + f.begin;
    f.size = static_cast<uint32_t>(std::remove(b, b + f.size, face) - b);
  }
  void Clear(uint32_t v) { fans_[v].size = 0; }
  uint32_t AddVertex() {
    fans_.push_back({static_cast<uint32_t>(pool_.size()), 0, kSlack});
    pool_.resize(pool_.size() + kSlack);
    return static_cast<uint32_t>(fans_.size() - 1);
  }
  size_t num_vertices() const { return fans_.size(); }
  // Renumbers faces by `remap` (every listed face must have a new number)
  // and repacks the pool in vertex order.
  void Remap(const std::vector<uint32_t>& remap) {
    std::vector<uint32_t>& pool = spare_;
    pool.clear();
    size_t total = 0;
    for (const Fan& f : fans_) total += f.size + kSlack;
    pool.reserve(total);
    for (Fan& f : fans_) {
      const uint32_t begin = static_cast<uint32_t>(pool.size());
      for (uint32_t i = 0; i < f.size; ++i) pool.push_back(remap[pool_[f.begin + i]]);
      pool.resize(pool.size() + kSlack);
      f = {begin, f.size, f.size + kSlack};
    }
    pool_.swap(pool);
  }

 private:
  static constexpr uint32_t kSlack = 4;
  struct Fan {
    uint32_t begin, size, cap;
  };
  std::vector<Fan> fans_;
  std::vector<uint32_t> pool_, spare_;
};

// An indexed triangle mesh with per-vertex face lists, edited in place by edge
// collapses, splits and flips (each keeps a closed manifold closed and manifold
// and preserves the faces' orientation) and tangential smoothing.
class MeshEditor {
 public:
  // `min_normal_cosine`: the fold-over guard of collapses and flips.
  MeshEditor(const TriangleMesh& input, double min_normal_cosine) : min_normal_cosine_(min_normal_cosine) {
    const size_t n = input.num_vertices();
    pos_ = input.positions;
    alive_v_.assign(n, 1);
    parent_.resize(n);
    for (uint32_t i = 0; i < n; ++i) parent_[i] = i;
    referenced_.assign(n, 0);
    mark_.assign(n, 0);
    faces_.clear();
    faces_.reserve(input.faces.size());
    for (const Triangle& t : input.faces) {
      if (t[0].value >= n || t[1].value >= n || t[2].value >= n) continue;
      if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) continue;
      faces_.push_back({t[0].value, t[1].value, t[2].value});
      for (int k = 0; k < 3; ++k) referenced_[t[k].value] = 1;
    }
    alive_f_.assign(faces_.size(), 1);
    {
      std::vector<uint32_t>& counts = ws_.scratch;
      counts.assign(n, 0);
      for (const Face& t : faces_) {
        for (uint32_t w : t) ++counts[w];
      }
      vfaces_.Init(counts);
    }
    for (uint32_t f = 0; f < faces_.size(); ++f) {
      for (uint32_t w : faces_[f]) vfaces_.Push(w, f);
    }
    LockIrregularVertices();
  }

  // Drops dead faces and renumbers the live ones in their order, so later
  // passes (which scan every face) no longer walk the faces the first
  // collapse removed: on an EPVH hull that is three quarters of them.
  void CompactFaces() {
    std::vector<uint32_t>& remap = ws_.scratch;
    remap.assign(faces_.size(), UINT32_MAX);
    uint32_t k = 0;
    for (uint32_t f = 0; f < faces_.size(); ++f) {
      if (!alive_f_[f]) continue;
      remap[f] = k;
      faces_[k++] = faces_[f];
    }
    faces_.resize(k);
    alive_f_.assign(k, 1);
    vfaces_.Remap(remap);
  }

  ~MeshEditor() { ws_.in_use = false; }
  MeshEditor(const MeshEditor&) = delete;
  MeshEditor& operator=(const MeshEditor&) = delete;

  size_t locked() const { return static_cast<size_t>(std::count(locked_.begin(), locked_.end(), 1)); }

  // Shortest edges first, in sorted passes rather than with a priority queue:
  // each pass sorts the edges shorter than the target once and collapses them
  // in that order (an edge changed by an earlier collapse is re-measured when
  // its turn comes, and new short edges wait for the next pass). This keeps
  // the shortest-first order nearly exact at a fraction of the cost of a heap,
  // which was the hot loop of the whole segmentation.
  // Collapses edges shorter than `target` (midpoint placement) unless a
  // resulting edge would be longer than `max_edge`.
  size_t CollapseShortEdges(double target, double max_edge, int max_passes = 8) {
    const double target2 = target * target;
    const double max_edge2 = std::isfinite(max_edge) ? max_edge * max_edge : std::numeric_limits<double>::infinity();
    size_t collapses = 0;
    std::vector<Entry>& entries = ws_.entries;
    for (int pass = 0; pass < max_passes; ++pass) {
      entries.clear();
      for (uint32_t f = 0; f < faces_.size(); ++f) {
        if (!alive_f_[f]) continue;
        for (int k = 0; k < 3; ++k) {
          const uint32_t a = faces_[f][k], b = faces_[f][(k + 1) % 3];
          // Each interior edge is seen from both of its faces; keep one.
          if (a > b || locked_[a] || locked_[b]) continue;
          const double len2 = (pos_[a] - pos_[b]).squaredNorm();  // order by squared length: no sqrt
          if (len2 < target2) entries.push_back({static_cast<float>(len2), a, b});
        }
      }
      std::sort(entries.begin(), entries.end(),
                [](const Entry& x, const Entry& y) { return x.length < y.length; });
      size_t done = 0;
      for (const Entry& e : entries) {
        if (!alive_v_[e.a] || !alive_v_[e.b]) continue;
        if ((pos_[e.a] - pos_[e.b]).squaredNorm() >= target2) continue;
        if (TryCollapse(e.a, e.b, max_edge2, 1e-12 * target2)) ++done;
      }
      collapses += done;
      if (done == 0) break;
    }
    return collapses;
  }

  // Splits every edge longer than `max_edge` at its midpoint, longest first,
  // until none is left (a sliver's long edges are halved until they fit).
  // Only edges with exactly two oppositely oriented faces are split, so
  // boundary and non-manifold edges stay as they are.
  size_t SplitLongEdges(double max_edge) {
    const double max_edge2 = max_edge * max_edge;
    size_t splits = 0;
    std::vector<Entry>& entries = ws_.entries;
    for (int pass = 0; pass < 32; ++pass) {
      entries.clear();
      for (uint32_t f = 0; f < faces_.size(); ++f) {
        if (!alive_f_[f]) continue;
        for (int k = 0; k < 3; ++k) {
          const uint32_t a = faces_[f][k], b = faces_[f][(k + 1) % 3];
          if (a > b || (locked_[a] && locked_[b])) continue;
          const double len2 = (pos_[a] - pos_[b]).squaredNorm();
          if (len2 > max_edge2) entries.push_back({static_cast<float>(len2), a, b});
        }
      }
      if (entries.empty()) break;
      std::sort(entries.begin(), entries.end(),
                [](const Entry& x, const Entry& y) { return x.length > y.length; });
      size_t done = 0;
      for (const Entry& e : entries) done += TrySplit(e.a, e.b) ? 1 : 0;
      splits += done;
      if (done == 0) break;
    }
    return splits;
  }

  // Flips edges whose flip brings the four vertices' valences closer to 6
  // (Botsch & Kobbelt's regularisation; 4 on a boundary is never reached since
  // locked vertices are not touched), when the two faces are nearly coplanar
  // so the surface keeps its shape.
  size_t FlipEdges(double coplanar_cosine) {
    size_t flips = 0;
    std::vector<std::pair<uint32_t, uint32_t>>& edges = ws_.edges;
    edges.clear();
    for (uint32_t f = 0; f < faces_.size(); ++f) {
      if (!alive_f_[f]) continue;
      for (int k = 0; k < 3; ++k) {
        const uint32_t a = faces_[f][k], b = faces_[f][(k + 1) % 3];
        if (a < b) edges.emplace_back(a, b);
      }
    }
    for (const auto& [a, b] : edges) flips += TryFlip(a, b, coplanar_cosine) ? 1 : 0;
    return flips;
  }

  // One Jacobi step of tangential relaxation: each free vertex moves by
  // `lambda` towards the centroid of its neighbours, projected on its tangent
  // plane (the area-weighted vertex normal), so the surface keeps its place
  // while the vertices spread evenly.
  void SmoothTangential(double lambda) {
    const size_t n = pos_.size();
    std::vector<Eigen::Vector3d>& normal = ws_.normal;
    normal.assign(n, Eigen::Vector3d::Zero());
    for (uint32_t f = 0; f < faces_.size(); ++f) {
      if (!alive_f_[f]) continue;
      const Face& t = faces_[f];
      const Eigen::Vector3d nf = FaceNormal(pos_[t[0]], pos_[t[1]], pos_[t[2]]);
      for (uint32_t w : t) normal[w] += nf;
    }
    std::vector<Eigen::Vector3d>& next = ws_.next;
    next = pos_;
    for (uint32_t v = 0; v < n; ++v) {
      if (!alive_v_[v] || locked_[v] || vfaces_[v].empty()) continue;
      const double len = normal[v].norm();
      if (len <= 0.0) continue;
      const Eigen::Vector3d nv = normal[v] / len;
      Neighbours(v, na_);
      if (na_.empty()) continue;
      Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
      for (uint32_t w : na_) centroid += pos_[w];
      centroid /= static_cast<double>(na_.size());
      Eigen::Vector3d d = centroid - pos_[v];
      d -= nv * nv.dot(d);
      next[v] = pos_[v] + lambda * d;
    }
    pos_.swap(next);
  }

  SimplifiedMesh Output(size_t input_vertices) const {
    SimplifiedMesh out;
    std::vector<uint32_t> index(pos_.size(), UINT32_MAX);
    for (uint32_t v = 0; v < pos_.size(); ++v) {
      if (alive_v_[v] && referenced_[v] && !vfaces_[v].empty()) {
        index[v] = static_cast<uint32_t>(out.mesh.positions.size());
        out.mesh.positions.push_back(pos_[v]);
      }
    }
    for (uint32_t f = 0; f < faces_.size(); ++f) {
      if (!alive_f_[f]) continue;
      const Face& t = faces_[f];
      out.mesh.faces.push_back({VertexId(index[t[0]]), VertexId(index[t[1]]), VertexId(index[t[2]])});
    }
    out.vertex_of_input.resize(input_vertices);
    for (uint32_t v = 0; v < input_vertices; ++v) {
      uint32_t r = v;
      while (parent_[r] != r) r = parent_[r];
      out.vertex_of_input[v] = index[r] == UINT32_MAX ? VertexId() : VertexId(index[r]);
    }
    return out;
  }

 private:
  struct Entry {
    float length;
    uint32_t a, b;
  };

  // A vertex is locked when one of its edges does not have exactly two
  // oppositely oriented faces, or its faces do not form a single closed fan.
  void LockIrregularVertices() {
    locked_.assign(pos_.size(), 0);
    // (first neighbour after v, face) per face of v: a short list, searched linearly.
    std::vector<std::pair<uint32_t, uint32_t>> next_face;
    auto find = [&](uint32_t x) -> int64_t {
      for (const auto& [key, f] : next_face) {
        if (key == x) return f;
      }
      return -1;
    };
    for (uint32_t v = 0; v < pos_.size(); ++v) {
      const FaceFans::Span fs = vfaces_[v];
      if (fs.empty()) continue;
      next_face.clear();
      bool ok = true;
      for (uint32_t f : fs) {
        const Face& t = faces_[f];
        const int k = t[0] == v ? 0 : (t[1] == v ? 1 : 2);
        const uint32_t x = t[(k + 1) % 3];
        if (find(x) >= 0) ok = false;  // edge v→x used twice: non-manifold or flipped
        next_face.emplace_back(x, f);
      }
      if (ok) {
        // Walk the fan: face (v, x, y) is followed by the face starting (v, y, ·).
        uint32_t f = fs[0];
        size_t steps = 0;
        do {
          const Face& t = faces_[f];
          const int k = t[0] == v ? 0 : (t[1] == v ? 1 : 2);
          const int64_t next = find(t[(k + 2) % 3]);
          if (next < 0) {
            ok = false;  // boundary edge
            break;
          }
          f = static_cast<uint32_t>(next);
          ++steps;
        } while (f != fs[0] && steps <= fs.size());
        if (steps != fs.size()) ok = false;
      }
      if (!ok) locked_[v] = 1;
    }
  }

  // Distinct neighbours of v (unordered), de-duplicated with generation marks
  // instead of a sort: this runs several times per collapse.
  void Neighbours(uint32_t v, std::vector<uint32_t>& out) {
    out.clear();
    const uint32_t g = NextMark();
    for (uint32_t f : vfaces_[v]) {
      for (uint32_t w : faces_[f]) {
        if (w != v && mark_[w] != g) {
          mark_[w] = g;
          out.push_back(w);
        }
      }
    }
  }
  // Neighbours of a free vertex (a single closed fan): the vertex after v in
  // each of its faces.
  void FanNeighbours(uint32_t v, std::vector<uint32_t>& out) const {
    out.clear();
    for (uint32_t f : vfaces_[v]) {
      const Face& t = faces_[f];
      out.push_back(t[0] == v ? t[1] : (t[1] == v ? t[2] : t[0]));
    }
  }
  uint32_t NextMark() {
    if (++mark_gen_ == 0) {
      std::fill(mark_.begin(), mark_.end(), 0);
      mark_gen_ = 1;
    }
    return mark_gen_;
  }

  static Eigen::Vector3d FaceNormal(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
    return (b - a).cross(c - a);
  }

  // `tiny`: a face whose doubled area falls to this is degenerate (refused).
  // `max_edge2`: squared length limit of the edges the collapse creates.
  bool TryCollapse(uint32_t a, uint32_t b, double max_edge2, double tiny) {
    // The two faces on edge a–b and their opposite vertices c, d. a and b
    // are free (never locked), so each is the centre of one closed fan and
    // its neighbours are the vertices that follow it in its faces, each met
    // once: N(a) is gathered (and marked) in the same walk.
    uint32_t shared[2];
    int count = 0;
    const uint32_t g = NextMark();
    na_.clear();
    for (uint32_t f : vfaces_[a]) {
      const Face& t = faces_[f];
      const int k = t[0] == a ? 0 : (t[1] == a ? 1 : 2);
      const uint32_t x = t[(k + 1) % 3], y = t[(k + 2) % 3];
      na_.push_back(x);
      mark_[x] = g;
      if (x == b || y == b) {
        if (count < 2) shared[count] = f;
        ++count;
      }
    }
    if (count != 2) return false;
    auto opposite = [&](uint32_t f) {
      const Face& t = faces_[f];
      for (uint32_t w : t) {
        if (w != a && w != b) return w;
      }
      return UINT32_MAX;
    };
    const uint32_t c = opposite(shared[0]), d = opposite(shared[1]);
    if (c == d || c == UINT32_MAX || d == UINT32_MAX) return false;

    FanNeighbours(b, nb_);
    // Link condition (Dey et al. 1999): the common neighbours of a and b are
    // exactly c and d, otherwise the collapse pinches the surface.
    {
      size_t common = 0;
      for (uint32_t w : nb_) common += mark_[w] == g ? 1 : 0;
      if (common != 2) return false;
    }
    // No vertex may fall below valence 3 (that would create a degenerate fan).
    if (na_.size() + nb_.size() < 7) return false;
    // c and d each lose a face; on a free (closed-fan) vertex faces =
    // neighbours, so the face count is the valence.
    for (uint32_t w : {c, d}) {
      if (locked_[w]) {
        Neighbours(w, nc_);
        if (nc_.size() <= 3) return false;
      } else if (vfaces_[w].size() <= 3) {
        return false;
      }
    }

    const Eigen::Vector3d p = 0.5 * (pos_[a] + pos_[b]);
    if (std::isfinite(max_edge2)) {
      for (uint32_t w : na_) {
        if (w != b && (pos_[w] - p).squaredNorm() > max_edge2) return false;
      }
      for (uint32_t w : nb_) {
        if (w != a && (pos_[w] - p).squaredNorm() > max_edge2) return false;
      }
    }
    // Fold-over test on every face that survives the collapse.
    for (uint32_t v : {a, b}) {
      for (uint32_t f : vfaces_[v]) {
        if (f == shared[0] || f == shared[1]) continue;
        const Face& t = faces_[f];
        const Eigen::Vector3d n_old = FaceNormal(pos_[t[0]], pos_[t[1]], pos_[t[2]]);
        std::array<Eigen::Vector3d, 3> q = {pos_[t[0]], pos_[t[1]], pos_[t[2]]};
        for (int k = 0; k < 3; ++k) {
          if (t[k] == a || t[k] == b) q[k] = p;
        }
        const Eigen::Vector3d n_new = FaceNormal(q[0], q[1], q[2]);
        const double lo = n_old.norm(), ln = n_new.norm();
        if (ln <= tiny) return false;
        if (lo > 0.0 && n_old.dot(n_new) < min_normal_cosine_ * lo * ln) return false;
      }
    }

    // Apply: remove the two shared faces, re-point b's faces to a.
    for (uint32_t f : {shared[0], shared[1]}) {
      alive_f_[f] = 0;
      for (uint32_t w : faces_[f]) vfaces_.Remove(w, f);
    }
    // Room first: a's list must not move while b's is read.
    vfaces_.Reserve(a, static_cast<uint32_t>(vfaces_[a].size() + vfaces_[b].size()));
    for (uint32_t f : vfaces_[b]) {
      for (uint32_t& w : faces_[f]) {
        if (w == b) w = a;
      }
      vfaces_.Push(a, f);
    }
    vfaces_.Clear(b);
    alive_v_[b] = 0;
    parent_[b] = a;
    pos_[a] = p;
    return true;
  }

  // The two faces on edge a–b, f0 traversing a→b and f1 traversing b→a, and
  // their third vertices c (of f0) and d (of f1). False unless the edge has
  // exactly two such faces.
  bool EdgeFaces(uint32_t a, uint32_t b, uint32_t& f0, uint32_t& f1, uint32_t& c, uint32_t& d) const {
    int n0 = 0, n1 = 0;
    for (uint32_t f : vfaces_[a]) {
      const Face& t = faces_[f];
      const int k = t[0] == a ? 0 : (t[1] == a ? 1 : 2);
      if (t[(k + 1) % 3] == b) {
        f0 = f;
        c = t[(k + 2) % 3];
        ++n0;
      } else if (t[(k + 2) % 3] == b) {
        f1 = f;
        d = t[(k + 1) % 3];
        ++n1;
      }
    }
    return n0 == 1 && n1 == 1 && c != d;
  }

  static void Replace(Face& t, uint32_t from, uint32_t to) {
    for (uint32_t& w : t) {
      if (w == from) w = to;
    }
  }
  void RemoveFaceOf(uint32_t v, uint32_t f) { vfaces_.Remove(v, f); }
  uint32_t NewFace(const Face& t) {
    const uint32_t f = static_cast<uint32_t>(faces_.size());
    faces_.push_back(t);
    alive_f_.push_back(1);
    for (uint32_t w : t) vfaces_.Push(w, f);
    return f;
  }

  // (a, b, c) + (b, a, d) → (a, m, c), (m, b, c), (b, m, d), (m, a, d).
  bool TrySplit(uint32_t a, uint32_t b) {
    if (!alive_v_[a] || !alive_v_[b]) return false;
    uint32_t f0 = 0, f1 = 0, c = 0, d = 0;
    if (!EdgeFaces(a, b, f0, f1, c, d)) return false;
    const uint32_t m = static_cast<uint32_t>(pos_.size());
    pos_.push_back(0.5 * (pos_[a] + pos_[b]));
    vfaces_.AddVertex();
    alive_v_.push_back(1);
    locked_.push_back(0);
    referenced_.push_back(1);
    parent_.push_back(m);
    mark_.push_back(0);
    Face t0 = faces_[f0], t1 = faces_[f1];
    Face n0 = t0, n1 = t1;
    Replace(t0, b, m);  // (a, m, c)
    Replace(n0, a, m);  // (m, b, c)
    Replace(t1, a, m);  // (b, m, d)
    Replace(n1, b, m);  // (m, a, d)
    faces_[f0] = t0;
    faces_[f1] = t1;
    RemoveFaceOf(b, f0);
    RemoveFaceOf(a, f1);
    vfaces_.Push(m, f0);
    vfaces_.Push(m, f1);
    NewFace(n0);
    NewFace(n1);
    return true;
  }

  // (a, b, c) + (b, a, d) → (c, a, d) + (d, b, c).
  bool TryFlip(uint32_t a, uint32_t b, double coplanar_cosine) {
    if (!alive_v_[a] || !alive_v_[b]) return false;
    uint32_t f0 = 0, f1 = 0, c = 0, d = 0;
    if (!EdgeFaces(a, b, f0, f1, c, d)) return false;
    if (locked_[a] || locked_[b] || locked_[c] || locked_[d]) return false;
    // Valences (faces = neighbours on a closed fan).
    const int va = static_cast<int>(vfaces_[a].size()), vb = static_cast<int>(vfaces_[b].size());
    const int vc = static_cast<int>(vfaces_[c].size()), vd = static_cast<int>(vfaces_[d].size());
    if (va <= 3 || vb <= 3) return false;
    auto dev = [](int x) { return (x - 6) * (x - 6); };
    const int before = dev(va) + dev(vb) + dev(vc) + dev(vd);
    const int after = dev(va - 1) + dev(vb - 1) + dev(vc + 1) + dev(vd + 1);
    if (after >= before) return false;
    // c–d must not be an edge already (the flip would duplicate it).
    for (uint32_t f : vfaces_[c]) {
      const Face& t = faces_[f];
      if (t[0] == d || t[1] == d || t[2] == d) return false;
    }
    const Eigen::Vector3d n0 = FaceNormal(pos_[a], pos_[b], pos_[c]);
    const Eigen::Vector3d n1 = FaceNormal(pos_[b], pos_[a], pos_[d]);
    const double l0 = n0.norm(), l1 = n1.norm();
    if (l0 <= 0.0 || l1 <= 0.0 || n0.dot(n1) < coplanar_cosine * l0 * l1) return false;
    const Eigen::Vector3d m0 = FaceNormal(pos_[c], pos_[a], pos_[d]);
    const Eigen::Vector3d m1 = FaceNormal(pos_[d], pos_[b], pos_[c]);
    // The new faces must keep the orientation of the old pair (flipping the
    // diagonal of a non-convex quad would fold it over).
    const Eigen::Vector3d avg = (n0 / l0 + n1 / l1).normalized();
    const double k0 = m0.norm(), k1 = m1.norm();
    if (k0 <= 1e-12 * l0 || k1 <= 1e-12 * l1) return false;
    if (m0.dot(avg) < coplanar_cosine * k0 || m1.dot(avg) < coplanar_cosine * k1) return false;
    faces_[f0] = {c, a, d};
    faces_[f1] = {d, b, c};
    RemoveFaceOf(b, f0);
    RemoveFaceOf(a, f1);
    vfaces_.Push(d, f0);
    vfaces_.Push(c, f1);
    return true;
  }

  // The editor's arrays live in one workspace per thread, reused by every
  // editor of that thread: fresh arrays of this size every frame cost more
  // in page faults (a few hundred per frame) than many of the edits.
  struct Workspace {
    std::vector<Eigen::Vector3d> pos;
    std::vector<Face> faces;
    std::vector<uint8_t> alive_f;
    FaceFans vfaces;
    std::vector<uint8_t> alive_v, locked, referenced;
    std::vector<uint32_t> parent;
    std::vector<uint32_t> na, nb, nc;
    std::vector<uint32_t> mark;
    // Scratch of the passes.
    std::vector<Entry> entries;
    std::vector<std::pair<uint32_t, uint32_t>> edges;
    std::vector<Eigen::Vector3d> normal, next;
    std::vector<uint32_t> scratch;
    bool in_use = false;
  };
  // The thread's workspace, or a private one when an editor of this thread
  // already holds it (editors are not nested today; this keeps it safe).
  static Workspace& AcquireWorkspace(std::unique_ptr<Workspace>& own) {
    thread_local Workspace workspace;
    Workspace* w = &workspace;
    if (w->in_use) {
      own = std::make_unique<Workspace>();
      w = own.get();
    }
    w->in_use = true;
    return *w;
  }

  const double min_normal_cosine_;
  std::unique_ptr<Workspace> own_workspace_;
  Workspace& ws_ = AcquireWorkspace(own_workspace_);
  std::vector<Eigen::Vector3d>& pos_ = ws_.pos;
  std::vector<Face>& faces_ = ws_.faces;
  std::vector<uint8_t>& alive_f_ = ws_.alive_f;
  FaceFans& vfaces_ = ws_.vfaces;
  std::vector<uint8_t>& alive_v_ = ws_.alive_v;
  std::vector<uint8_t>& locked_ = ws_.locked;
  std::vector<uint8_t>& referenced_ = ws_.referenced;
  std::vector<uint32_t>& parent_ = ws_.parent;
  std::vector<uint32_t>& na_ = ws_.na;
  std::vector<uint32_t>& nb_ = ws_.nb;
  std::vector<uint32_t>& nc_ = ws_.nc;
  std::vector<uint32_t>& mark_ = ws_.mark;
  uint32_t mark_gen_ = 0;
};

}  // namespace

Result<SimplifiedMesh> RemeshToEdgeLength(const TriangleMesh& input, const RemeshOptions& options) {
  HC_RETURN_IF_ERROR(options.Validate());
  const double target = options.target_edge_length;
  const double high = options.split_factor * target, low = options.collapse_factor * target;
  MeshEditor editor(input, options.min_normal_cosine);
  size_t splits = 0, collapses = 0, flips = 0;
  // EPVH vertices crowd along the contour generators (many per centimetre)
  // while the cone-face strips between them are tens of centimetres long.
  // Splitting first (Botsch & Kobbelt's order) would add thousands of
  // vertices along the strips only to collapse them again with the crowd;
  // collapsing the crowd first, guarded against fold-overs only, removes most
  // of the input for a fraction of the operations, and the splits then fill
  // the strips once.
  collapses += editor.CollapseShortEdges(options.crowd_factor * target, std::numeric_limits<double>::infinity(),
                                         /*max_passes=*/4);
  editor.CompactFaces();
  for (int it = 0; it < options.iterations; ++it) {
    splits += editor.SplitLongEdges(high);
    collapses += editor.CollapseShortEdges(low, high, /*max_passes=*/3);
    flips += editor.FlipEdges(options.flip_coplanar_cosine);
    if (options.smoothing > 0.0) editor.SmoothTangential(options.smoothing);
  }
  SimplifiedMesh out = editor.Output(input.num_vertices());
  out.collapses = collapses;
  out.splits = splits;
  out.flips = flips;
  out.locked_vertices = editor.locked();
  out.average_edge_length = out.mesh.AverageEdgeLength();
  return out;
}

Result<SimplifiedMesh> SimplifyToEdgeLength(const TriangleMesh& input, const SimplifyOptions& options) {
  HC_RETURN_IF_ERROR(options.Validate());
  MeshEditor editor(input, options.min_normal_cosine);
  const size_t collapses =
      editor.CollapseShortEdges(options.target_edge_length, options.max_edge_factor * options.target_edge_length);
  SimplifiedMesh out = editor.Output(input.num_vertices());
  out.collapses = collapses;
  out.locked_vertices = editor.locked();
  out.average_edge_length = out.mesh.AverageEdgeLength();
  return out;
}

}  // namespace hullcast::tracking
