#include "tracking/simplify.h"

#include <algorithm>
#include <Eigen/Geometry>
#include <array>
#include <cmath>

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

  // Shortest edges first, in sorted passes rather than with a priority queue:
  // each pass sorts the edges shorter than the target once and collapses them
  // in that order (an edge changed by an earlier collapse is re-measured when
  // its turn comes, and new short edges wait for the next pass). This keeps
  // the shortest-first order nearly exact at a fraction of the cost of a heap,
  // which was the hot loop of the whole segmentation.
  size_t Run() {
    const double target = options_.target_edge_length;
    size_t collapses = 0;
    std::vector<Entry> entries;
    for (int pass = 0; pass < 8; ++pass) {
      entries.clear();
      for (uint32_t f = 0; f < faces_.size(); ++f) {
        if (!alive_f_[f]) continue;
        for (int k = 0; k < 3; ++k) {
          const uint32_t a = faces_[f][k], b = faces_[f][(k + 1) % 3];
          // Each interior edge is seen from both of its faces; keep one.
          if (a > b || locked_[a] || locked_[b]) continue;
          const double len = (pos_[a] - pos_[b]).norm();
          if (len < target) entries.push_back({static_cast<float>(len), a, b});
        }
      }
      std::sort(entries.begin(), entries.end(),
                [](const Entry& x, const Entry& y) { return x.length < y.length; });
      size_t done = 0;
      for (const Entry& e : entries) {
        if (!alive_v_[e.a] || !alive_v_[e.b]) continue;
        if ((pos_[e.a] - pos_[e.b]).norm() >= target) continue;
        if (TryCollapse(e.a, e.b)) ++done;
      }
      collapses += done;
      if (done == 0) break;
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
      const auto& fs = vfaces_[v];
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
    return true;
  }

  const SimplifyOptions& options_;
  std::vector<Eigen::Vector3d> pos_;
  std::vector<Face> faces_;
  std::vector<uint8_t> alive_f_;
  std::vector<std::vector<uint32_t>> vfaces_;
  std::vector<uint8_t> alive_v_, locked_, referenced_;
  std::vector<uint32_t> parent_;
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
