#include "tracking/simplify.h"

#include <algorithm>
#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <queue>
#include <unordered_map>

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

namespace {

using Face = std::array<uint32_t, 3>;

class Collapser {
 public:
  Collapser(const TriangleMesh& input, const SimplifyOptions& options) : options_(options) {
    const size_t n = input.num_vertices();
    pos_ = input.positions;
    vfaces_.resize(n);
    alive_v_.assign(n, 1);
    stamp_.assign(n, 0);
    parent_.resize(n);
    for (uint32_t i = 0; i < n; ++i) parent_[i] = i;
    referenced_.assign(n, 0);
    mark_.assign(n, 0);
    for (const Triangle& t : input.faces) {
      if (t[0].value >= n || t[1].value >= n || t[2].value >= n) continue;
      if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) continue;
      const uint32_t f = static_cast<uint32_t>(faces_.size());
      faces_.push_back({t[0].value, t[1].value, t[2].value});
      alive_f_.push_back(1);
      for (int k = 0; k < 3; ++k) {
        vfaces_[t[k].value].push_back(f);
        referenced_[t[k].value] = 1;
      }
    }
    LockIrregularVertices();
  }

  size_t locked() const { return static_cast<size_t>(std::count(locked_.begin(), locked_.end(), 1)); }

  size_t Run() {
    const double target = options_.target_edge_length;
    for (uint32_t v = 0; v < pos_.size(); ++v) {
      for (uint32_t f : vfaces_[v]) {
        for (int k = 0; k < 3; ++k) {
          const uint32_t a = faces_[f][k], b = faces_[f][(k + 1) % 3];
          if (a == v && a < b) Push(a, b, target);
          if (b == v && b < a) Push(b, a, target);
        }
      }
    }
    // One O(n) heapify of the initial edges instead of n pushes.
    std::make_heap(heap_.begin(), heap_.end(), std::greater<Entry>());
    heap_ready_ = true;
    size_t collapses = 0;
    while (!heap_.empty()) {
      std::pop_heap(heap_.begin(), heap_.end(), std::greater<Entry>());
      const Entry e = heap_.back();
      heap_.pop_back();
      if (!alive_v_[e.a] || !alive_v_[e.b] || stamp_[e.a] != e.sa || stamp_[e.b] != e.sb) continue;
      if (TryCollapse(e.a, e.b)) ++collapses;
    }
    return collapses;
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
  // 16 bytes: the heap is the hot loop of the simplification. Stamps count
  // the moves of a vertex; 16 bits are plenty (a vertex moves a few times).
  struct Entry {
    float length;
    uint32_t a, b;
    uint16_t sa, sb;
    bool operator>(const Entry& o) const { return length > o.length; }
  };

  void Push(uint32_t a, uint32_t b, double target) {
    if (locked_[a] || locked_[b]) return;
    const double len = (pos_[a] - pos_[b]).norm();
    if (len < target) {
      heap_.push_back({static_cast<float>(len), a, b, stamp_[a], stamp_[b]});
      if (heap_ready_) std::push_heap(heap_.begin(), heap_.end(), std::greater<Entry>());
    }
  }

  // A vertex is locked when one of its edges does not have exactly two
  // oppositely oriented faces, or its faces do not form a single closed fan.
  void LockIrregularVertices() {
    locked_.assign(pos_.size(), 0);
    std::unordered_map<uint32_t, uint32_t> next_face;  // first neighbour after v → face
    for (uint32_t v = 0; v < pos_.size(); ++v) {
      const auto& fs = vfaces_[v];
      if (fs.empty()) continue;
      next_face.clear();
      bool ok = true;
      for (uint32_t f : fs) {
        const Face& t = faces_[f];
        const int k = t[0] == v ? 0 : (t[1] == v ? 1 : 2);
        const uint32_t x = t[(k + 1) % 3];
        if (!next_face.emplace(x, f).second) ok = false;  // edge v→x used twice: non-manifold or flipped
      }
      if (ok) {
        // Walk the fan: face (v, x, y) is followed by the face starting (v, y, ·).
        uint32_t f = fs[0];
        size_t steps = 0;
        do {
          const Face& t = faces_[f];
          const int k = t[0] == v ? 0 : (t[1] == v ? 1 : 2);
          const uint32_t y = t[(k + 2) % 3];
          const auto it = next_face.find(y);
          if (it == next_face.end()) {
            ok = false;  // boundary edge v–y
            break;
          }
          f = it->second;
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

  bool TryCollapse(uint32_t a, uint32_t b) {
    // The two faces on edge a–b and their opposite vertices c, d.
    uint32_t shared[2];
    int count = 0;
    for (uint32_t f : vfaces_[a]) {
      const Face& t = faces_[f];
      if (t[0] == b || t[1] == b || t[2] == b) {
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

    Neighbours(b, nb_);
    Neighbours(a, na_);  // leaves N(a) marked with the current generation
    // Link condition (Dey et al. 1999): the common neighbours of a and b are
    // exactly c and d, otherwise the collapse pinches the surface.
    {
      const uint32_t g = mark_gen_;
      size_t common = 0;
      for (uint32_t w : nb_) common += mark_[w] == g ? 1 : 0;
      if (common != 2) return false;
    }
    // No vertex may fall below valence 3 (that would create a degenerate fan).
    if (na_.size() + nb_.size() < 7) return false;
    Neighbours(c, nc_);
    if (nc_.size() <= 3) return false;
    Neighbours(d, nc_);
    if (nc_.size() <= 3) return false;

    const Eigen::Vector3d p = 0.5 * (pos_[a] + pos_[b]);
    const double max_edge = options_.max_edge_factor * options_.target_edge_length;
    for (uint32_t w : na_) {
      if (w != b && (pos_[w] - p).norm() > max_edge) return false;
    }
    for (uint32_t w : nb_) {
      if (w != a && (pos_[w] - p).norm() > max_edge) return false;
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
        if (ln <= 1e-12 * max_edge * max_edge) return false;
        if (lo > 0.0 && n_old.dot(n_new) < options_.min_normal_cosine * lo * ln) return false;
      }
    }

    // Apply: remove the two shared faces, re-point b's faces to a.
    for (uint32_t f : {shared[0], shared[1]}) {
      alive_f_[f] = 0;
      for (uint32_t w : faces_[f]) {
        auto& list = vfaces_[w];
        list.erase(std::remove(list.begin(), list.end(), f), list.end());
      }
    }
    for (uint32_t f : vfaces_[b]) {
      for (uint32_t& w : faces_[f]) {
        if (w == b) w = a;
      }
      vfaces_[a].push_back(f);
    }
    vfaces_[b].clear();
    alive_v_[b] = 0;
    parent_[b] = a;
    pos_[a] = p;
    // Only a moved: the queued edges of every other vertex keep their lengths
    // (a failed collapse re-checks its topology when popped, so c and d need
    // no new entries).
    ++stamp_[a];
    Neighbours(a, na_);
    for (uint32_t w : na_) Push(a, w, options_.target_edge_length);
    return true;
  }

  const SimplifyOptions& options_;
  std::vector<Eigen::Vector3d> pos_;
  std::vector<Face> faces_;
  std::vector<uint8_t> alive_f_;
  std::vector<std::vector<uint32_t>> vfaces_;
  std::vector<uint8_t> alive_v_, locked_, referenced_;
  std::vector<uint16_t> stamp_;
  std::vector<uint32_t> parent_;
  std::vector<Entry> heap_;
  bool heap_ready_ = false;
  std::vector<uint32_t> na_, nb_, nc_;
  std::vector<uint32_t> mark_;
  uint32_t mark_gen_ = 0;
};

}  // namespace

Result<SimplifiedMesh> SimplifyToEdgeLength(const TriangleMesh& input, const SimplifyOptions& options) {
  HC_RETURN_IF_ERROR(options.Validate());
  Collapser collapser(input, options);
  const size_t collapses = collapser.Run();
  SimplifiedMesh out = collapser.Output(input.num_vertices());
  out.collapses = collapses;
  out.locked_vertices = collapser.locked();
  out.average_edge_length = out.mesh.AverageEdgeLength();
  return out;
}

}  // namespace hullcast::tracking
