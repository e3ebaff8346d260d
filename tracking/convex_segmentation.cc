#include "tracking/convex_segmentation.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <numeric>
#include <sstream>
#include <unordered_map>

#include <time.h>

#include <tbb/task_group.h>

#include "core/clock.h"
#include "tracking/eccentricity.h"
#include "tracking/mesh_graph.h"
#include "tracking/point_index.h"
#include "tracking/ray_scene.h"

namespace hullcast::tracking {

Status SegmentationOptions::Validate() const {
  if (!(target_edge_length >= 0.0) || !std::isfinite(target_edge_length)) {
    return InvalidArgumentError("segmentation: target_edge_length must be >= 0");
  }
  if (target_edge_length == 0.0 && target_vertices < 8) {
    return InvalidArgumentError("segmentation: target_vertices must be >= 8");
  }
  if (!(epsilon_factor > 0.0)) return InvalidArgumentError("segmentation: epsilon_factor must be > 0");
  if (!(epsilon >= 0.0) || !std::isfinite(epsilon)) return InvalidArgumentError("segmentation: epsilon must be >= 0");
  if (!(visibility_margin_edges >= 0.0)) return InvalidArgumentError("segmentation: visibility_margin_edges must be >= 0");
  if (!(min_extent_epsilons >= 0.0)) return InvalidArgumentError("segmentation: min_extent_epsilons must be >= 0");
  if (max_depth < 0 || max_depth > 8) return InvalidArgumentError("segmentation: max_depth must be in [0, 8]");
  if (bridge_ring_samples < 1) return InvalidArgumentError("segmentation: bridge_ring_samples must be >= 1");
  if (!(duplicate_overlap > 0.0 && duplicate_overlap <= 1.0)) {
    return InvalidArgumentError("segmentation: duplicate_overlap must be in (0, 1]");
  }
  if (!(cover_overlap > 0.0 && cover_overlap <= 1.0)) {
    return InvalidArgumentError("segmentation: cover_overlap must be in (0, 1]");
  }
  if (eccentricity_samples < 1) return InvalidArgumentError("segmentation: eccentricity_samples must be >= 1");
  if (max_viewpoints < 1) return InvalidArgumentError("segmentation: max_viewpoints must be >= 1");
  RemeshOptions r = remesh;
  r.target_edge_length = 1.0;  // set per mesh
  HC_RETURN_IF_ERROR(r.Validate());
  HC_RETURN_IF_ERROR(interior.Validate());
  HC_RETURN_IF_ERROR(medial.Validate());
  HC_RETURN_IF_ERROR(visibility.Validate());
  return Status::Ok();
}

const char* SegmentKindName(SegmentKind kind) {
  switch (kind) {
    case SegmentKind::kConvexVolume: return "convex_volume";
    case SegmentKind::kTipVolume: return "tip_volume";
    case SegmentKind::kStub: return "stub";
    case SegmentKind::kComponent: return "component";
  }
  return "unknown";
}

std::string SegmentationSummary::ToString() const {
  std::ostringstream out;
  out << "segments=" << segments << " V=" << input_vertices << " simplified_V=" << simplified_vertices
      << " components=" << components << " medial_nodes=" << medial_nodes << " viewpoints=" << viewpoints
      << " rejected=" << rejected_volumes << " duplicates=" << duplicates << " repeats=" << covered_repeats << " rays=" << rays
      << " filled=" << filled_vertices << " eps=" << epsilon
      << " ms(simplify/interior/graph/visibility/decompose/total) wall=" << ms_simplify << "/" << ms_interior << "/"
      << ms_graph << "/" << ms_visibility << "/" << ms_decompose << "/" << ms_total << " cpu=" << cpu_ms_simplify
      << "/" << cpu_ms_interior << "/" << cpu_ms_graph << "/" << cpu_ms_visibility << "/" << cpu_ms_decompose << "/"
      << cpu_ms_total;
  for (const auto& w : warnings) out << "\n  warning: " << w;
  return out.str();
}

namespace {

double ThreadCpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

// Wall and thread-CPU time of one stage.
class StageTimer {
 public:
  StageTimer() : cpu0_(ThreadCpuMs()) {}
  void Reset() {
    wall_.Reset();
    cpu0_ = ThreadCpuMs();
  }
  // Adds the time since the last Reset (or construction) to *wall and *cpu.
  void AddTo(double* wall, double* cpu) const {
    *wall += wall_.ElapsedMs();
    *cpu += ThreadCpuMs() - cpu0_;
  }

 private:
  Stopwatch wall_;
  double cpu0_;
};

// A segment during the computation: medial nodes of the simplified mesh.
struct NodeSegment {
  std::vector<uint32_t> nodes;  // sorted
  SegmentKind kind;
  int depth;
};

// Distance from a point to the surface (its nearest vertex) as the bridge test
// of §2.5.1 asks it, thousands of times per frame along bridges between ring
// vertices: answered from a lazily filled grid of cell-centre distances
// where that decides it, by a kd-tree query otherwise. The distance is
// 1-Lipschitz, so a cell centre at distance d_c bounds every point of its
// cell to [d_c - r, d_c + r] (r = half the cell diagonal): "within the limit"
// and "beyond it" are exact whenever the interval does not straddle the
// limit. The side of a far point is taken from the normal of the cell
// centre's nearest vertex, which for a point more than ε off the surface is
// the nearest vertex or one next to it.
class SurfaceDistanceGrid {
 public:
  SurfaceDistanceGrid(const TriangleMesh& mesh, const PointIndex& index, double limit)
      : mesh_(mesh), index_(index), limit_(limit) {
    if (mesh.positions.empty() || !(limit > 0.0)) return;
    lo_ = hi_ = mesh.positions[0];
    for (const auto& p : mesh.positions) {
      lo_ = lo_.cwiseMin(p);
      hi_ = hi_.cwiseMax(p);
    }
    // Cells of limit/5 (r ≈ 0.17 limit: most samples decided by the grid),
    // coarser if the box would need more than about half a million cells (a
    // crowd of actors).
    cell_ = limit / 5.0;
    const Eigen::Vector3d span = hi_ - lo_;
    while (((span / cell_).array() + 1.0).prod() > 5e5) cell_ *= 1.5;
    for (int k = 0; k < 3; ++k) dims_[k] = static_cast<int64_t>(std::floor(span[k] / cell_)) + 1;
    radius_ = 0.5 * std::sqrt(3.0) * cell_;
    // Reused per thread: a fresh allocation of this size every frame costs
    // more in page faults than the queries it saves.
    thread_local std::vector<uint32_t> nearest;
    thread_local std::vector<float> distance;
    nearest.assign(static_cast<size_t>(dims_[0] * dims_[1] * dims_[2]), kUnknown);
    distance.resize(nearest.size());
    nearest_ = &nearest;
    distance_ = &distance;
  }

  // True when p lies farther than the limit from the surface, outside it.
  bool FarOutside(const Eigen::Vector3d& p) {
    if (!nearest_) return false;
    int64_t c[3];
    for (int k = 0; k < 3; ++k) {
      c[k] = static_cast<int64_t>(std::floor((p[k] - lo_[k]) / cell_));
      if (c[k] < 0 || c[k] >= dims_[k]) return ExactFarOutside(p);  // off the box (rounding)
    }
    const size_t i = static_cast<size_t>((c[2] * dims_[1] + c[1]) * dims_[0] + c[0]);
    std::vector<uint32_t>& nearest = *nearest_;
    if (nearest[i] == kUnknown) {
      const Eigen::Vector3d centre = lo_ + cell_ * Eigen::Vector3d(c[0] + 0.5, c[1] + 0.5, c[2] + 0.5);
      // A search bounded by the distance that decides "near" is several
      // times cheaper than an open one (the kd-tree prunes every cell past
      // the bound) and finds the same vertex when one is that close; only a
      // centre beyond it needs the open search, for its nearest vertex's side.
      const double bound = limit_ + radius_;
      double d2 = 0.0;
      uint32_t u = index_.NearestWithin(centre, bound * bound, &d2);
      if (u == kUnknown) u = index_.Nearest(centre, &d2);
      nearest[i] = u;
      (*distance_)[i] = static_cast<float>(std::sqrt(d2));
    }
    const double dc = (*distance_)[i];
    if (dc + radius_ <= limit_) return false;
    if (dc - radius_ > limit_) {
      const uint32_t u = nearest[i];
      return (p - mesh_.positions[u]).dot(mesh_.normals[u]) > 0.0;
    }
    return ExactFarOutside(p);
  }

 private:
  static constexpr uint32_t kUnknown = UINT32_MAX;
  bool ExactFarOutside(const Eigen::Vector3d& p) const {
    double d2 = 0.0;
    const uint32_t u = index_.Nearest(p, &d2);
    if (u == kUnknown || d2 <= limit_ * limit_) return false;
    return (p - mesh_.positions[u]).dot(mesh_.normals[u]) > 0.0;
  }

  const TriangleMesh& mesh_;
  const PointIndex& index_;
  double limit_;
  Eigen::Vector3d lo_ = Eigen::Vector3d::Zero(), hi_ = Eigen::Vector3d::Zero();
  double cell_ = 1.0, radius_ = 0.0;
  int64_t dims_[3] = {0, 0, 0};
  std::vector<uint32_t>* nearest_ = nullptr;  // per cell: nearest vertex of its centre, or kUnknown
  std::vector<float>* distance_ = nullptr;    // and its distance
};

class Segmenter {
 public:
  Segmenter(const TriangleMesh& mesh, const VertexGraph& vgraph, const MedialGraph& graph, const RayScene& scene,
            const PointIndex& surface_index, const SegmentationOptions& options, double edge, double eps,
            SegmentationSummary& summary)
      : mesh_(mesh),
        vgraph_(vgraph),
        graph_(graph),
        surface_index_(surface_index),
        options_(options),
        edge_(edge),
        eps_(eps),
        summary_(summary),
        viewpoint_oracle_(mesh, scene, options.visibility_margin_edges * edge),
        tip_oracle_(mesh, scene, options.visibility_margin_edges * edge),
        distance_grid_(mesh, surface_index, eps + 0.5 * edge),
        node_segments_(graph.num_nodes()) {}

  // Algorithm 1: viewpoints in order of ρ until no node is free.
  //
  // The next viewpoint depends only on which nodes the volumes so far took,
  // not on their decomposition, so it is known as soon as a volume is grown:
  // it is grown on a second thread while this one decomposes the current
  // volume (in order, so segments, repeats and ids are as in a serial run).
  // The two threads see the mesh through separate visibility caches (viewpoint
  // volumes here, tips in the decomposition); visibility is a fixed function
  // of viewpoint and vertex, so only the ray count can differ.
  void Run(const std::vector<double>& rho) {
    const size_t n = graph_.num_nodes();
    std::vector<uint32_t> order(n);
    std::iota(order.begin(), order.end(), 0u);
    std::stable_sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) { return rho[a] > rho[b]; });
    std::vector<uint8_t> free(n, 1);
    size_t cursor = 0;
    // The next free node in ρ order, or -1 when none is left (or the guard on
    // the number of viewpoints stops the loop).
    auto next_viewpoint = [&]() -> int64_t {
      while (cursor < n && !free[order[cursor]]) ++cursor;
      if (cursor >= n) return -1;
      if (summary_.viewpoints >= options_.max_viewpoints) {
        summary_.warnings.push_back("stopped after max_viewpoints=" + std::to_string(options_.max_viewpoints) +
                                    " viewpoints; remaining vertices were given their nearest segment");
        return -1;
      }
      ++summary_.viewpoints;
      return order[cursor++];
    };
    int64_t w = next_viewpoint();
    if (w < 0) return;
    VisibleVolume vv = Grow(static_cast<uint32_t>(w), nullptr, viewpoint_oracle_);
    while (true) {
      free[w] = 0;
      for (uint32_t x : vv.nodes) free[x] = 0;
      const int64_t w_next = next_viewpoint();
      VisibleVolume vv_next;
      double wall_next = 0.0, cpu_next = 0.0;
      tbb::task_group next_task;
      if (w_next >= 0) {
        next_task.run([&] {
          const StageTimer timer;  // on the thread that grows it
          vv_next = ComputeVisibleVolume(graph_, mesh_, viewpoint_oracle_, static_cast<uint32_t>(w_next), nullptr,
                                         options_.visibility);
          timer.AddTo(&wall_next, &cpu_next);
        });
      }
      if (vv.extent < options_.min_extent_epsilons * eps_) {
        ++summary_.rejected_volumes;
      } else {
        Decompose(vv, 0, SegmentKind::kConvexVolume);
      }
      const StageTimer wait;
      next_task.wait();
      // Time this thread spent waiting for the next volume counts as
      // visibility here (the decomposition's share is taken from the rest).
      wait.AddTo(&main_visibility_ms_, &main_visibility_cpu_ms_);
      summary_.ms_visibility += wall_next;
      summary_.cpu_ms_visibility += cpu_next;
      if (w_next < 0) break;
      w = w_next;
      vv = std::move(vv_next);
    }
    summary_.rays = viewpoint_oracle_.rays() + tip_oracle_.rays();
  }

  const std::vector<NodeSegment>& segments() const { return segments_; }
  // Wall and thread-CPU milliseconds this thread spent growing volumes or
  // waiting for one grown on the other thread.
  double main_visibility_ms() const { return main_visibility_ms_; }
  double main_visibility_cpu_ms() const { return main_visibility_cpu_ms_; }

 private:
  // On the calling thread (the first viewpoint and the tips of the decomposition).
  VisibleVolume Grow(uint32_t viewpoint, const std::vector<uint8_t>* allowed, VisibilityOracle& oracle) {
    const StageTimer timer;
    VisibleVolume vv = ComputeVisibleVolume(graph_, mesh_, oracle, viewpoint, allowed, options_.visibility);
    double wall = 0.0, cpu = 0.0;
    timer.AddTo(&wall, &cpu);
    summary_.ms_visibility += wall;
    summary_.cpu_ms_visibility += cpu;
    main_visibility_ms_ += wall;
    main_visibility_cpu_ms_ += cpu;
    return vv;
  }

  // §2.4.3: tips = local maxima of the medial-tree distance plus occluding
  // tips, non-maximum suppression within ε (or within the tip's medial ball,
  // whichever is larger: a thick part's end has many maxima in one ball).
  std::vector<uint32_t> FindTips(const VisibleVolume& vv) const {
    std::vector<uint32_t> candidates;
    for (uint32_t x : vv.nodes) {
      const double dx = vv.distance[x];
      if (dx < eps_) continue;
      bool is_max = true;
      for (uint32_t e = graph_.offsets[x]; e < graph_.offsets[x + 1] && is_max; ++e) {
        const double dy = vv.distance[graph_.targets[e]];
        if (std::isfinite(dy) && dy > dx) is_max = false;
      }
      if (is_max) candidates.push_back(x);
    }
    for (uint32_t x : vv.occluding_tips) {
      if (vv.distance[x] >= eps_) candidates.push_back(x);
    }
    std::sort(candidates.begin(), candidates.end());
    candidates.erase(std::unique(candidates.begin(), candidates.end()), candidates.end());
    std::sort(candidates.begin(), candidates.end(),
              [&](uint32_t a, uint32_t b) { return vv.distance[a] > vv.distance[b]; });
    std::vector<uint32_t> tips;
    for (uint32_t x : candidates) {
      bool keep = true;
      for (uint32_t t : tips) {
        const double r = std::max({eps_, graph_.radius[x], graph_.radius[t]});
        if ((graph_.nodes[x] - graph_.nodes[t]).squaredNorm() < r * r) {
          keep = false;
          break;
        }
      }
      if (keep) tips.push_back(x);
    }
    return tips;
  }

  // §2.5.1: the bridge between two ring vertices is a concavity deeper than ε
  // when some point of it lies farther than ε outside the surface. The distance
  // to the surface is taken to the nearest vertex (an overestimate by at most
  // about half an edge, hence the half-edge allowance); the side from that
  // vertex's normal, which is reliable because the nearest surface point's
  // normal points at the query.
  bool BridgeOutside(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    const Eigen::Vector3d d = b - a;
    const double len = d.norm();
    const double step = std::max(0.5 * eps_, 0.5 * edge_);
    const int samples = static_cast<int>(std::floor(len / step));
    for (int i = 1; i <= samples; ++i) {
      if (distance_grid_.FarOutside(a + d * (static_cast<double>(i) / (samples + 1)))) return true;
    }
    return false;
  }

  std::vector<uint32_t> RingSamples(uint32_t node) const {
    const auto& ring = graph_.rings[node];
    std::vector<uint32_t> out;
    const size_t want = static_cast<size_t>(options_.bridge_ring_samples);
    if (ring.size() <= want) return ring;
    for (size_t i = 0; i < want; ++i) out.push_back(ring[(i * ring.size()) / want]);
    return out;
  }

  // Depends on the two tips' rings and the surface only, not on the volume
  // that asks: the recursion and later viewpoints ask about the same tips
  // again (a limb's end is a tip of every volume that reaches it), so the
  // answer is kept per pair.
  bool Compatible(uint32_t ta, uint32_t tb) {
    const uint64_t key = (uint64_t{std::min(ta, tb)} << 32) | std::max(ta, tb);
    if (const auto it = compatible_.find(key); it != compatible_.end()) return it->second;
    const std::vector<uint32_t> ra = RingSamples(ta), rb = RingSamples(tb);
    bool ok = true;
    for (size_t i = 0; i < ra.size() && ok; ++i) {
      for (size_t j = 0; j < rb.size() && ok; ++j) {
        // Ordered from the lower tip so the answer does not depend on who asks.
        const uint32_t va = ta < tb ? ra[i] : rb[j], vb = ta < tb ? rb[j] : ra[i];
        if (BridgeOutside(mesh_.positions[va], mesh_.positions[vb])) ok = false;
      }
    }
    compatible_.emplace(key, ok);
    return ok;
  }

  bool AllCompatible(const std::vector<uint32_t>& tips) {
    // Farthest pairs first: they are the likeliest to bridge a concavity.
    std::vector<std::pair<double, std::pair<uint32_t, uint32_t>>> pairs;
    for (size_t i = 0; i < tips.size(); ++i) {
      for (size_t j = i + 1; j < tips.size(); ++j) {
        pairs.push_back({(graph_.nodes[tips[i]] - graph_.nodes[tips[j]]).squaredNorm(), {tips[i], tips[j]}});
      }
    }
    std::sort(pairs.begin(), pairs.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
    for (const auto& p : pairs) {
      if (!Compatible(p.second.first, p.second.second)) return false;
    }
    return true;
  }

  // True when `nodes` (without repeats) share duplicate_overlap of
  // themselves with one segment found before.
  bool RepeatsSegment(const std::vector<uint32_t>& nodes) {
    shared_.assign(segments_.size(), 0);
    for (uint32_t x : nodes) {
      for (uint32_t s : node_segments_[x]) ++shared_[s];
    }
    for (size_t s = 0; s < segments_.size(); ++s) {
      if (static_cast<double>(shared_[s]) >= options_.duplicate_overlap * static_cast<double>(nodes.size())) return true;
    }
    return false;
  }

  void Emit(std::vector<uint32_t> nodes, SegmentKind kind, int depth) {
    std::sort(nodes.begin(), nodes.end());
    nodes.erase(std::unique(nodes.begin(), nodes.end()), nodes.end());
    if (nodes.empty()) return;
    // A repetition of an earlier segment (the recursion from a star's centre
    // re-finds the limbs its earlier viewpoints found) is dropped.
    if (RepeatsSegment(nodes)) {
      ++summary_.duplicates;
      return;
    }
    const uint32_t id = static_cast<uint32_t>(segments_.size());
    for (uint32_t x : nodes) node_segments_[x].push_back(id);
    segments_.push_back({std::move(nodes), kind, depth});
  }

  double ExtentOf(const std::vector<uint32_t>& nodes) const {
    std::vector<uint32_t> surface;
    for (uint32_t x : nodes) surface.insert(surface.end(), graph_.rings[x].begin(), graph_.rings[x].end());
    std::sort(surface.begin(), surface.end());
    surface.erase(std::unique(surface.begin(), surface.end()), surface.end());
    return ApproximateDiameter(mesh_.positions, surface);
  }

  void Decompose(const VisibleVolume& vv, int depth, SegmentKind kind) {
    const std::vector<uint32_t> tips = FindTips(vv);
    if (tips.size() <= 1 || depth >= options_.max_depth || AllCompatible(tips)) {
      Emit(vv.nodes, kind, depth);
      return;
    }
    // Not convex: a visible volume from each tip, restricted to this volume.
    const size_t n = graph_.num_nodes();
    std::vector<uint8_t> inside(n, 0), covered(n, 0);
    for (uint32_t x : vv.nodes) inside[x] = 1;
    for (uint32_t t : tips) {
      if (covered[t]) continue;
      VisibleVolume sub = Grow(t, &inside, tip_oracle_);
      ++summary_.tip_volumes;
      for (uint32_t x : sub.nodes) covered[x] = 1;
      if (sub.extent < options_.min_extent_epsilons * eps_) continue;
      if (RepeatsSegment(sub.nodes)) {
        // The tip sees a part found before (a limb that an earlier viewpoint
        // or an earlier tip of this recursion took, and decomposed then):
        // recursing into it again would only re-find its pieces. Bounds the
        // recursion's work on noisy hulls, whose volumes have a dozen tips.
        ++summary_.duplicates;
        continue;
      }
      if (sub.nodes.size() * 20 >= vv.nodes.size() * 19) {
        // The tip sees (almost) the whole parent: recursing would not shrink it.
        Emit(sub.nodes, SegmentKind::kTipVolume, depth + 1);
      } else {
        Decompose(sub, depth + 1, SegmentKind::kTipVolume);
      }
    }
    // The stub: connected pieces of what no tip volume took.
    std::vector<uint8_t> seen(n, 0);
    for (uint32_t s : vv.nodes) {
      if (covered[s] || seen[s]) continue;
      std::vector<uint32_t> piece{s};
      seen[s] = 1;
      for (size_t i = 0; i < piece.size(); ++i) {
        const uint32_t x = piece[i];
        for (uint32_t e = graph_.offsets[x]; e < graph_.offsets[x + 1]; ++e) {
          const uint32_t y = graph_.targets[e];
          if (inside[y] && !covered[y] && !seen[y]) {
            seen[y] = 1;
            piece.push_back(y);
          }
        }
      }
      if (ExtentOf(piece) >= options_.min_extent_epsilons * eps_) Emit(std::move(piece), SegmentKind::kStub, depth);
    }
  }

  const TriangleMesh& mesh_;
  const VertexGraph& vgraph_;
  const MedialGraph& graph_;
  const PointIndex& surface_index_;
  const SegmentationOptions& options_;
  double edge_, eps_;
  SegmentationSummary& summary_;
  // Separate caches: the viewpoint volumes are grown on a second thread
  // while the decomposition grows its tips' volumes on this one.
  VisibilityOracle viewpoint_oracle_, tip_oracle_;
  double main_visibility_ms_ = 0.0, main_visibility_cpu_ms_ = 0.0;
  // The bridge limit is ε plus half an edge: the distance is taken to the
  // nearest vertex, an overestimate by at most about half an edge.
  SurfaceDistanceGrid distance_grid_;
  std::vector<NodeSegment> segments_;
  std::vector<std::vector<uint32_t>> node_segments_;
  std::vector<uint32_t> shared_;  // scratch of RepeatsSegment
  std::unordered_map<uint64_t, bool> compatible_;  // per tip pair (lower << 32 | higher)
};

// Cleans the input into something the later steps can rely on: faces with
// out-of-range or repeated indices are dropped (with a warning).
TriangleMesh CleanInput(const TriangleMesh& mesh, SegmentationSummary& summary) {
  TriangleMesh clean;
  clean.positions = mesh.positions;
  size_t dropped = 0;
  const size_t n = mesh.num_vertices();
  for (const Triangle& t : mesh.faces) {
    const bool in_range = t[0].value < n && t[1].value < n && t[2].value < n;
    const bool distinct = t[0] != t[1] && t[1] != t[2] && t[0] != t[2];
    bool finite = in_range;
    if (in_range) {
      for (const VertexId v : t) finite = finite && mesh.positions[v.value].allFinite();
    }
    if (in_range && distinct && finite) {
      clean.faces.push_back(t);
    } else {
      ++dropped;
    }
  }
  if (dropped > 0) {
    summary.warnings.push_back("dropped " + std::to_string(dropped) +
                               " faces with out-of-range, repeated or non-finite vertices");
  }
  return clean;
}

}  // namespace

Result<SegmentationResult> SegmentConvex(const TriangleMesh& input, const SegmentationOptions& options) {
  HC_RETURN_IF_ERROR(options.Validate());
  const StageTimer total;
  SegmentationResult result;
  SegmentationSummary& summary = result.summary;
  summary.input_vertices = input.num_vertices();
  summary.input_faces = input.num_faces();
  result.primary.assign(input.num_vertices(), -1);

  const TriangleMesh clean = CleanInput(input, summary);
  if (clean.faces.empty()) {
    summary.warnings.push_back("mesh has no valid faces: nothing to segment");
    total.AddTo(&summary.ms_total, &summary.cpu_ms_total);
    return result;
  }
  // The topology report only feeds warnings: it is computed on a second
  // thread while the first one remeshes (both only read `clean`).
  TopologyReport topo;
  tbb::task_group topology_task;
  topology_task.run([&] { topo = AnalyzeTopology(clean); });
  StageTimer watch;
  RemeshOptions simplify = options.remesh;
  simplify.target_edge_length = options.target_edge_length;
  if (simplify.target_edge_length <= 0.0) {
    // Near-equilateral triangles, F ≈ 2V: area ≈ 2V · (√3/4) l².
    const double area = clean.SurfaceArea();
    simplify.target_edge_length =
        std::sqrt(2.0 * area / (std::sqrt(3.0) * static_cast<double>(options.target_vertices)));
  }
  Result<SimplifiedMesh> remeshed = InvalidArgumentError("not remeshed");
  if (simplify.target_edge_length > 0.0 && std::isfinite(simplify.target_edge_length)) {
    remeshed = RemeshToEdgeLength(clean, simplify);
  }
  topology_task.wait();
  summary.components = topo.components;
  if (topo.boundary_edges > 0) {
    summary.warnings.push_back("mesh is not closed (" + std::to_string(topo.boundary_edges) +
                               " boundary edges): thickness rays may escape through holes");
  }
  if (topo.non_manifold_edges > 0 || topo.non_manifold_vertices > 0 || topo.inconsistent_edges > 0) {
    summary.warnings.push_back("mesh is not manifold (" + std::to_string(topo.non_manifold_edges) +
                               " non-manifold edges, " + std::to_string(topo.non_manifold_vertices) +
                               " non-manifold vertices, " + std::to_string(topo.inconsistent_edges) +
                               " inconsistently oriented edges): those vertices are not simplified");
  }
  if (topo.components > 1) {
    summary.warnings.push_back("mesh has " + std::to_string(topo.components) +
                               " connected components (several objects); each is segmented separately");
  }

  // 1. Simplification (§2.5.1), started above.
  if (!(simplify.target_edge_length > 0.0) || !std::isfinite(simplify.target_edge_length)) {
    summary.warnings.push_back("mesh has zero surface area: nothing to segment");
    total.AddTo(&summary.ms_total, &summary.cpu_ms_total);
    return result;
  }
  HC_ASSIGN_OR_RETURN(SimplifiedMesh simplified, std::move(remeshed));
  TriangleMesh& mesh = simplified.mesh;
  summary.simplified_vertices = mesh.num_vertices();
  summary.simplified_faces = mesh.num_faces();
  summary.collapses = simplified.collapses;
  summary.splits = simplified.splits;
  summary.flips = simplified.flips;
  const double edge = simplified.average_edge_length;
  summary.average_edge_length = edge;
  const double eps = options.epsilon > 0.0 ? options.epsilon : options.epsilon_factor * edge;
  summary.epsilon = eps;
  mesh.ComputeVertexNormals();
  if (mesh.SignedVolume() < 0.0) {
    // An inside-out mesh (clockwise faces): inward rays would leave the object.
    for (auto& nrm : mesh.normals) nrm = -nrm;
    summary.warnings.push_back("mesh is oriented inside out (negative volume); normals were flipped");
  }
  watch.AddTo(&summary.ms_simplify, &summary.cpu_ms_simplify);

  // 2. Interior points (§2.4.1).
  watch.Reset();
  // The BVH is built on a second thread while this one builds the vertex
  // graph and the surface kd-tree (all three only read the mesh).
  Result<RayScene> built = InternalError("embree: scene not built");
  tbb::task_group scene_task;
  scene_task.run([&] { built = RayScene::Build(mesh.positions, mesh.faces); });
  const VertexGraph vgraph = BuildVertexGraph(mesh);
  const PointIndex surface_index(mesh.positions);
  scene_task.wait();
  HC_ASSIGN_OR_RETURN(RayScene scene, std::move(built));
  const InteriorPoints interior = ComputeInteriorPoints(mesh, vgraph, scene, options.interior);
  if (interior.misses * 10 > mesh.num_vertices()) {
    summary.warnings.push_back(std::to_string(interior.misses) + " of " + std::to_string(mesh.num_vertices()) +
                               " thickness rays found no surface (open mesh or wrong orientation)");
  }
  watch.AddTo(&summary.ms_interior, &summary.cpu_ms_interior);

  // 3. Medial graph and surface rings.
  watch.Reset();
  const MedialGraph graph = BuildMedialGraph(vgraph, interior, surface_index, edge, options.medial);
  summary.medial_nodes = graph.num_nodes();
  summary.medial_edges = graph.targets.size() / 2;
  // ρ (§2.5.2): geodesic eccentricity on the medial graph, the coarse graph
  // the thesis approximates it on; each node weighs as many vertices as
  // mapped into it, so the mean stays a mean over the surface.
  std::vector<double> rho;
  {
    VertexGraph coarse;
    coarse.offsets = graph.offsets;
    coarse.targets = graph.targets;
    coarse.lengths = graph.lengths;
    std::vector<double> weight(graph.num_nodes(), 0.0);
    for (size_t v = 0; v < mesh.num_vertices(); ++v) weight[graph.node_of_vertex[v]] += 1.0;
    rho = GeodesicEccentricity(coarse, options.eccentricity_samples, &weight);
  }
  watch.AddTo(&summary.ms_graph, &summary.cpu_ms_graph);

  // 4. Visible volumes and their decomposition (§2.4.2–2.4.3).
  watch.Reset();
  Segmenter segmenter(mesh, vgraph, graph, scene, surface_index, options, edge, eps, summary);
  segmenter.Run(rho);

  // 5. Segments on the simplified surface, the primary segment of each vertex
  // (the segment of the medial ball that touches it most closely: the node
  // minimising |v - x| - r_x), and coverage of what no volume reached.
  const size_t nv = mesh.num_vertices();
  std::vector<NodeSegment> node_segments;
  {
    // Greedy cover, smallest first (§3.4.1 applied to one frame).
    const auto& all = segmenter.segments();
    // Each segment's surface as a set (order does not matter below): rings
    // overlap, so duplicates are dropped with per-segment stamps, not a sort.
    std::vector<std::vector<uint32_t>> verts(all.size());
    std::vector<uint32_t> stamp(nv, UINT32_MAX);
    for (size_t s = 0; s < all.size(); ++s) {
      for (uint32_t x : all[s].nodes) {
        for (uint32_t v : graph.rings[x]) {
          if (stamp[v] != s) {
            stamp[v] = static_cast<uint32_t>(s);
            verts[s].push_back(v);
          }
        }
      }
    }
    std::vector<size_t> order(all.size());
    std::iota(order.begin(), order.end(), size_t{0});
    std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return verts[a].size() < verts[b].size(); });
    std::vector<uint8_t> covered(nv, 0);
    std::vector<uint8_t> keep(all.size(), 0);
    for (size_t s : order) {
      size_t already = 0;
      for (uint32_t v : verts[s]) already += covered[v];
      if (static_cast<double>(already) >= options.cover_overlap * static_cast<double>(verts[s].size())) {
        ++summary.covered_repeats;
        continue;
      }
      keep[s] = 1;
      for (uint32_t v : verts[s]) covered[v] = 1;
    }
    for (size_t s = 0; s < all.size(); ++s) {
      if (keep[s]) node_segments.push_back(all[s]);  // discovery order kept: ids follow the viewpoints
    }
  }
  std::vector<std::vector<uint32_t>> seg_vertices(node_segments.size());
  std::vector<int32_t> primary(nv, -1);
  std::vector<double> best(nv, std::numeric_limits<double>::infinity());
  std::vector<size_t> best_size(nv, 0);
  for (size_t s = 0; s < node_segments.size(); ++s) {
    auto& sv = seg_vertices[s];
    const size_t size = node_segments[s].nodes.size();
    for (uint32_t x : node_segments[s].nodes) {
      for (uint32_t v : graph.rings[x]) {
        sv.push_back(v);
        const double score = (mesh.positions[v] - graph.nodes[x]).norm() - graph.radius[x];
        // Ties (one node in overlapping segments) go to the smaller segment.
        if (score < best[v] - 1e-12 || (score <= best[v] + 1e-12 && size < best_size[v])) {
          best[v] = score;
          best_size[v] = size;
          primary[v] = static_cast<int32_t>(s);
        }
      }
    }
    std::sort(sv.begin(), sv.end());
    sv.erase(std::unique(sv.begin(), sv.end()), sv.end());
  }
  std::vector<SegmentKind> kinds;
  std::vector<int> depths;
  for (const auto& s : node_segments) {
    kinds.push_back(s.kind);
    depths.push_back(s.depth);
  }
  std::vector<std::vector<uint32_t>> seg_nodes;
  for (const auto& s : node_segments) seg_nodes.push_back(s.nodes);
  // Uncovered vertices: breadth-first from covered ones along mesh edges, so
  // each joins the segment of its nearest covered vertex on the surface.
  {
    std::deque<uint32_t> queue;
    for (uint32_t v = 0; v < nv; ++v) {
      if (primary[v] >= 0) queue.push_back(v);
    }
    while (!queue.empty()) {
      const uint32_t v = queue.front();
      queue.pop_front();
      for (uint32_t e = vgraph.offsets[v]; e < vgraph.offsets[v + 1]; ++e) {
        const uint32_t w = vgraph.targets[e];
        if (primary[w] < 0) {
          primary[w] = primary[v];
          seg_vertices[primary[w]].push_back(w);
          ++summary.filled_vertices;
          queue.push_back(w);
        }
      }
    }
    // Components that no segment touches (too small for a visible volume, or
    // cut off by max_viewpoints) become segments of their own.
    uint32_t num_comp = 0;
    const std::vector<uint32_t> comp = ConnectedComponents(vgraph, &num_comp);
    std::vector<int32_t> comp_segment(num_comp, -1);
    size_t tiny = 0;
    for (uint32_t v = 0; v < nv; ++v) {
      if (primary[v] >= 0) continue;
      int32_t& s = comp_segment[comp[v]];
      if (s < 0) {
        s = static_cast<int32_t>(seg_vertices.size());
        seg_vertices.emplace_back();
        seg_nodes.emplace_back();
        kinds.push_back(SegmentKind::kComponent);
        depths.push_back(0);
        ++tiny;
      }
      primary[v] = s;
      seg_vertices[s].push_back(v);
      seg_nodes[s].push_back(graph.node_of_vertex[v]);
    }
    if (tiny > 0) {
      summary.warnings.push_back(std::to_string(tiny) + " component(s) too small for a visible volume (extent < " +
                                 std::to_string(options.min_extent_epsilons) + " eps) kept as one segment each");
    }
    for (auto& sv : seg_vertices) {
      std::sort(sv.begin(), sv.end());
      sv.erase(std::unique(sv.begin(), sv.end()), sv.end());
    }
  }
  {
    double wall = 0.0, cpu = 0.0;
    watch.AddTo(&wall, &cpu);
    summary.ms_segment = wall;
    summary.ms_decompose = std::max(0.0, wall - segmenter.main_visibility_ms());
    summary.cpu_ms_decompose = std::max(0.0, cpu - segmenter.main_visibility_cpu_ms());
  }

  // 6. Back to the input mesh: each input vertex follows the vertex it was
  // collapsed into (or, if no face used it, the nearest simplified vertex).
  std::vector<uint32_t> simple_of_input(input.num_vertices());
  for (size_t v = 0; v < input.num_vertices(); ++v) {
    const VertexId s = simplified.vertex_of_input[v];
    if (s.valid()) {
      simple_of_input[v] = s.value;
    } else {
      simple_of_input[v] = input.positions[v].allFinite() ? surface_index.Nearest(input.positions[v]) : 0;
    }
  }
  std::vector<std::vector<uint32_t>> inputs_of_simple(nv);
  for (size_t v = 0; v < input.num_vertices(); ++v) inputs_of_simple[simple_of_input[v]].push_back(static_cast<uint32_t>(v));
  result.segments.resize(seg_vertices.size());
  for (size_t s = 0; s < seg_vertices.size(); ++s) {
    Segment& seg = result.segments[s];
    seg.kind = kinds[s];
    seg.depth = depths[s];
    for (uint32_t v : seg_vertices[s]) {
      for (uint32_t iv : inputs_of_simple[v]) seg.vertices.push_back(VertexId(iv));
    }
    std::sort(seg.vertices.begin(), seg.vertices.end());
    for (const VertexId v : seg.vertices) seg.centroid += input.positions[v.value];
    if (!seg.vertices.empty()) seg.centroid /= static_cast<double>(seg.vertices.size());
    seg.extent = ApproximateDiameter(mesh.positions, seg_vertices[s]);
    std::vector<uint32_t> nodes = seg_nodes[s];
    std::sort(nodes.begin(), nodes.end());
    nodes.erase(std::unique(nodes.begin(), nodes.end()), nodes.end());
    for (uint32_t x : nodes) seg.medial_points.push_back(graph.nodes[x]);
  }
  for (size_t v = 0; v < input.num_vertices(); ++v) result.primary[v] = primary[simple_of_input[v]];
  summary.segments = result.segments.size();
  total.AddTo(&summary.ms_total, &summary.cpu_ms_total);
  return result;
}

}  // namespace hullcast::tracking
