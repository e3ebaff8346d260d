#include "recon/epvh.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <mutex>
#include <sstream>

#include <emmintrin.h>

#include <Eigen/Dense>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "core/clock.h"
#include "core/log.h"
#include "recon/contours.h"
#include "recon/epvh_epipolar.h"
#include "recon/predicates.h"
#include "recon/triangulate.h"
#include "recon/view_cone.h"

namespace hullcast::recon {

Status EpvhOptions::Validate() const {
  if (!(border_tolerance_px >= 0)) return InvalidArgumentError("border_tolerance_px must be >= 0");
  if (!(border_margin > 0)) return InvalidArgumentError("border_margin must be > 0");
  if (!(walk_bound_scale >= 1)) return InvalidArgumentError("walk_bound_scale must be >= 1");
  if (!(grid_cell_px > 0)) return InvalidArgumentError("grid_cell_px must be > 0");
  if (!(min_component_volume_ratio >= 0 && min_component_volume_ratio < 1))
    return InvalidArgumentError("min_component_volume_ratio must be in [0, 1)");
  if (max_grid_cells < 1 || max_grid_cells > 4096) return InvalidArgumentError("max_grid_cells must be in [1, 4096]");
  return Status::Ok();
}

std::string EpvhSummary::ToString() const {
  std::ostringstream os;
  os << "cameras " << cameras_used << "/" << cameras << ", contour vertices " << contour_vertices
     << ", viewing edges " << viewing_edges << ", vertices " << hull_vertices << " (triple " << triple_points
     << "), faces " << hull_faces << ", triangles " << output_triangles << ", closed " << closed << ", manifold "
     << manifold << ", degenerate " << degenerate_total() << ", ms " << ms_total << " (prep " << ms_prepare
     << ", rays " << ms_viewing_edges << ", walks " << ms_walks << ", faces " << ms_faces << ", topo "
     << ms_topology << ")";
  // The degenerate events by kind, where any occurred (debugging a frame).
  const std::pair<const char*, size_t> kinds[] = {
      {"epipole_at_infinity", epipole_at_infinity}, {"collinear", collinear_tests},
      {"parallel", parallel_faces},                 {"centre_inside", centre_inside_rays},
      {"unbounded_rays", unbounded_rays},           {"unbounded_walks", unbounded_walks},
      {"walk_conflicts", walk_conflicts},           {"open_loops", open_loops},
      {"forced_ears", forced_ears},                 {"dropped_components", dropped_components},
      {"invalid_holes", invalid_holes},             {"unseen_components", unseen_components},
      {"complement_views", complement_views},       {"bounded_fallback", size_t(bounded_fallback)}};
  for (const auto& [name, count] : kinds) {
    if (count) os << " " << name << "=" << count;
  }
  return os.str();
}

namespace {

constexpr uint32_t kNone = std::numeric_limits<uint32_t>::max();
constexpr double kInf = std::numeric_limits<double>::infinity();

template <typename Fn>
void ParallelFor(bool parallel, size_t n, size_t grain, Fn&& fn) {
  if (!parallel || n <= grain) {
    for (size_t i = 0; i < n; ++i) fn(i);
    return;
  }
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, grain), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t i = r.begin(); i != r.end(); ++i) fn(i);
  });
}

// One cone face: the plane through a camera centre and a contour edge a → b
// (undistorted pixels), normal pointing out of the cone.
struct Face {
  uint32_t cam;
  uint32_t prev, next;  // neighbouring faces along the ring
  Eigen::Vector2d a, b;
  Eigen::Vector3d n;
  double d;
  bool convex_start;  // the contour vertex a (between prev and this face) is convex
  double Eval(const Eigen::Vector3d& x) const { return n.dot(x) + d; }
};

// Uniform grid over one camera's contour edges (face ids), CSR layout.
struct EdgeGrid {
  double x0 = 0, y0 = 0, cell = 1;
  int nx = 0, ny = 0;
  std::vector<uint32_t> start, items;
  // Chebyshev distance (in cells, saturated) from each cell to the nearest
  // cell holding an edge: a walk whose projection stays within the block of
  // empty cells around its first cell crosses no contour edge of this camera
  // and is skipped without visiting cells (most cameras see a hull point deep
  // inside or far outside their silhouette).
  std::vector<uint8_t> clear;
  double inv_cell = 1;

  // True when segment p→q provably crosses no edge: q lies strictly inside
  // the (2D - 1)² block of cells centred on p's cell, all of which are empty
  // (D = clear[p's cell]). An edge is filed in every cell it comes within
  // 1e-6 cell of (ForCellsAlong's slack), so empty cells hold no edge even
  // where a rounded cell index is off by one at a boundary; the 1e-9 margin
  // covers the rounding of q's cell coordinates.
  bool SegmentClear(const Eigen::Vector2d& p, const Eigen::Vector2d& q) const {
    if (nx == 0) return true;
    const double fx0 = (p.x() - x0) * inv_cell, fy0 = (p.y() - y0) * inv_cell;
    if (!(fx0 >= 0 && fy0 >= 0 && fx0 < nx && fy0 < ny)) return false;
    const int cx = int(fx0), cy = int(fy0);
    const int d = clear[size_t(cy) * nx + cx];
    if (d == 0) return false;
    constexpr double kMargin = 1e-9;
    const double fx1 = (q.x() - x0) * inv_cell, fy1 = (q.y() - y0) * inv_cell;
    return fx1 > cx - d + 1 + kMargin && fx1 < cx + d - kMargin && fy1 > cy - d + 1 + kMargin &&
           fy1 < cy + d - kMargin;
  }

  template <typename Fn>
  void ForCellsAlong(const Eigen::Vector2d& p, const Eigen::Vector2d& q, Fn&& fn) const;
};

struct Cam {
  const Camera* camera = nullptr;
  Eigen::Matrix<double, 3, 4> P;
  Eigen::Matrix3d R, Kinv;
  Eigen::Vector3d C, axis;
  uint32_t face_begin = 0, face_end = 0;
  bool used = false;
  // The cone is the complement of the bounded cone over the faces' rings
  // (recon/view_cone.h): behind the camera and outside the rings is inside.
  bool complement = false;
  EdgeGrid grid;
  // Start vertex of each face of this camera and the local index of the next
  // face along its ring (the epipolar index's input).
  std::vector<Eigen::Vector2d> pts;
  std::vector<uint32_t> next_local;
  std::array<double, 4> pts_box{};  // bounding box of pts: min x, min y, max x, max y
  Eigen::Vector3d Direction(const Eigen::Vector2d& px) const {
    return (R.transpose() * (Kinv * Eigen::Vector3d(px.x(), px.y(), 1.0))).normalized();
  }
};

// Liang–Barsky clip of p + s (q - p), s in [0, 1], to a box; false when outside.
bool ClipToBox(Eigen::Vector2d& p, Eigen::Vector2d& q, double x0, double y0, double x1, double y1) {
  double s0 = 0, s1 = 1;
  const Eigen::Vector2d d = q - p;
  const double pp[4] = {-d.x(), d.x(), -d.y(), d.y()};
  const double qq[4] = {p.x() - x0, x1 - p.x(), p.y() - y0, y1 - p.y()};
  for (int i = 0; i < 4; ++i) {
    if (pp[i] == 0) {
      if (qq[i] < 0) return false;
      continue;
    }
    const double r = qq[i] / pp[i];
    if (pp[i] < 0) {
      s0 = std::max(s0, r);
    } else {
      s1 = std::min(s1, r);
    }
    if (s0 > s1) return false;
  }
  const Eigen::Vector2d a = p + s0 * d, b = p + s1 * d;
  p = a;
  q = b;
  return true;
}

// The part t ∈ [0, t_end] of the line h0 + t·hd (homogeneous image points of
// one camera) that projects into the grid's box, in front of the camera, as
// its projected end points; false when there is none. Liang–Barsky on the four
// linear conditions x0·z ≤ x ≤ x1·z, y0·z ≤ y ≤ y1·z (together they imply
// z ≥ 0). Walks that start behind a camera (complement cones) are clipped here.
bool ClipToPyramid(const Eigen::Vector3d& h0, const Eigen::Vector3d& hd, const EdgeGrid& g, double t_end,
                   Eigen::Vector2d& p0, Eigen::Vector2d& p1) {
  if (g.nx == 0) return false;
  const double x0 = g.x0, x1 = g.x0 + g.nx * g.cell, y0 = g.y0, y1 = g.y0 + g.ny * g.cell;
  double ta = 0, tb = t_end;
  const double f0[4] = {h0.x() - x0 * h0.z(), x1 * h0.z() - h0.x(), h0.y() - y0 * h0.z(), y1 * h0.z() - h0.y()};
  const double fd[4] = {hd.x() - x0 * hd.z(), x1 * hd.z() - hd.x(), hd.y() - y0 * hd.z(), y1 * hd.z() - hd.y()};
  for (int i = 0; i < 4; ++i) {
    // f0 + t·fd ≥ 0
    if (fd[i] == 0) {
      if (f0[i] < 0) return false;
      continue;
    }
    const double r = -f0[i] / fd[i];
    if (fd[i] > 0) {
      ta = std::max(ta, r);
    } else {
      tb = std::min(tb, r);
    }
    if (!(ta <= tb)) return false;
  }
  const Eigen::Vector3d a = h0 + ta * hd, b = h0 + tb * hd;
  if (!(a.z() > 0) || !(b.z() > 0)) return false;  // through the camera centre
  p0 = a.head<2>() / a.z();
  p1 = b.head<2>() / b.z();
  return true;
}

// Calls fn(cell index) for every cell touched by segment pq (conservatively:
// pieces no longer than a cell, each covered by its bounding box of cells).
template <typename Fn>
void EdgeGrid::ForCellsAlong(const Eigen::Vector2d& p0, const Eigen::Vector2d& q0, Fn&& fn) const {
  if (nx == 0) return;
  constexpr double kSlack = 1e-6;
  {
    // A segment no longer than a cell inside the grid is covered by the
    // cells of its bounding box (the single-piece case below, without the
    // clipping): most walks project to a few pixels.
    const double fx0 = (std::min(p0.x(), q0.x()) - x0) / cell - kSlack;
    const double fx1 = (std::max(p0.x(), q0.x()) - x0) / cell + kSlack;
    const double fy0 = (std::min(p0.y(), q0.y()) - y0) / cell - kSlack;
    const double fy1 = (std::max(p0.y(), q0.y()) - y0) / cell + kSlack;
    if (fx0 >= 0 && fy0 >= 0 && fx1 < nx && fy1 < ny && fx1 - fx0 <= 1 && fy1 - fy0 <= 1) {
      const int cx0 = int(fx0), cx1 = int(fx1), cy0 = int(fy0), cy1 = int(fy1);
      for (int y = cy0; y <= cy1; ++y) {
        for (int x = cx0; x <= cx1; ++x) fn(y * nx + x);
      }
      return;
    }
  }
  Eigen::Vector2d p = p0, q = q0;
  if (!ClipToBox(p, q, x0, y0, x0 + nx * cell, y0 + ny * cell)) return;
  const double len = (q - p).norm();
  const int pieces = std::max(1, int(std::ceil(len / cell)));
  int last[4] = {-1, -1, -1, -1};  // recently emitted cells (consecutive pieces overlap)
  int nlast = 0;
  for (int k = 0; k < pieces; ++k) {
    const Eigen::Vector2d a = p + (q - p) * (double(k) / pieces);
    const Eigen::Vector2d b = p + (q - p) * (double(k + 1) / pieces);
    const int cx0 = std::clamp(int(std::floor((std::min(a.x(), b.x()) - x0) / cell - kSlack)), 0, nx - 1);
    const int cx1 = std::clamp(int(std::floor((std::max(a.x(), b.x()) - x0) / cell + kSlack)), 0, nx - 1);
    const int cy0 = std::clamp(int(std::floor((std::min(a.y(), b.y()) - y0) / cell - kSlack)), 0, ny - 1);
    const int cy1 = std::clamp(int(std::floor((std::max(a.y(), b.y()) - y0) / cell + kSlack)), 0, ny - 1);
    for (int y = cy0; y <= cy1; ++y) {
      for (int x = cx0; x <= cx1; ++x) {
        const int c = y * nx + x;
        bool seen = false;
        for (int i = 0; i < nlast; ++i) seen |= last[i] == c;
        if (seen) continue;
        last[nlast < 4 ? nlast++ : (k & 3)] = c;
        fn(c);
      }
    }
  }
}

void BuildGrid(const std::vector<Face>& faces, uint32_t begin, uint32_t end, const EpvhOptions& opt, EdgeGrid& g) {
  if (begin == end) return;
  double minx = kInf, miny = kInf, maxx = -kInf, maxy = -kInf;
  for (uint32_t f = begin; f < end; ++f) {
    for (const auto& p : {faces[f].a, faces[f].b}) {
      minx = std::min(minx, p.x());
      miny = std::min(miny, p.y());
      maxx = std::max(maxx, p.x());
      maxy = std::max(maxy, p.y());
    }
  }
  const double span = std::max(maxx - minx, maxy - miny);
  g.cell = std::max(opt.grid_cell_px, span / opt.max_grid_cells);
  g.x0 = minx - g.cell;
  g.y0 = miny - g.cell;
  g.inv_cell = 1 / g.cell;
  g.nx = int((maxx - g.x0) / g.cell) + 2;
  g.ny = int((maxy - g.y0) / g.cell) + 2;
  std::vector<std::pair<uint32_t, uint32_t>> pairs;  // (cell, face)
  pairs.reserve((end - begin) * 3);
  for (uint32_t f = begin; f < end; ++f) {
    g.ForCellsAlong(faces[f].a, faces[f].b, [&](int c) { pairs.push_back({uint32_t(c), f}); });
  }
  g.start.assign(size_t(g.nx) * g.ny + 1, 0);
  for (const auto& pr : pairs) ++g.start[pr.first + 1];
  for (size_t i = 1; i < g.start.size(); ++i) g.start[i] += g.start[i - 1];
  g.items.resize(pairs.size());
  std::vector<uint32_t> fill(g.start.begin(), g.start.end() - 1);
  for (const auto& pr : pairs) g.items[fill[pr.first]++] = pr.second;
  // Two-pass chamfer transform (8-neighbourhood, Chebyshev metric). Each
  // row of a pass takes the three neighbours in the row before (a loop
  // without dependencies), then the running minimum along the row: the same
  // recurrence as visiting the cells one by one, at a few instructions a cell.
  const int nx = g.nx, ny = g.ny;
  g.clear.assign(size_t(nx) * ny, 255);
  uint8_t* cl = g.clear.data();
  for (size_t c = 0; c + 1 < g.start.size(); ++c) {
    if (g.start[c] != g.start[c + 1]) cl[c] = 0;
  }
  auto from_row = [nx](uint8_t* row, const uint8_t* other) {
    // row[x] = min(row[x], min(other[x - 1 .. x + 1]) + 1), saturated at 255.
    auto step = [](int m) { return m < 255 ? m + 1 : 255; };
    row[0] = uint8_t(std::min<int>(row[0], step(nx > 1 ? std::min(other[0], other[1]) : other[0])));
    for (int x = 1; x + 1 < nx; ++x) {
      row[x] = uint8_t(std::min<int>(row[x], step(std::min({other[x - 1], other[x], other[x + 1]}))));
    }
    if (nx > 1) row[nx - 1] = uint8_t(std::min<int>(row[nx - 1], step(std::min(other[nx - 2], other[nx - 1]))));
  };
  for (int y = 0; y < ny; ++y) {
    uint8_t* row = cl + size_t(y) * nx;
    if (y > 0) from_row(row, row - nx);
    for (int x = 1; x < nx; ++x) row[x] = uint8_t(std::min<int>(row[x], std::min(row[x - 1] + 1, 255)));
  }
  for (int y = ny - 1; y >= 0; --y) {
    uint8_t* row = cl + size_t(y) * nx;
    if (y + 1 < ny) from_row(row, row + nx);
    for (int x = nx - 2; x >= 0; --x) row[x] = uint8_t(std::min<int>(row[x], std::min(row[x + 1] + 1, 255)));
  }
}

// One camera pair (i, j): the image of camera i's centre in camera j and the
// epipolar index of camera j's contour edges around it (recon/epvh_epipolar.h).
struct PairBins {
  Eigen::Vector3d E = Eigen::Vector3d::Zero();  // P_j · C_i (homogeneous epipole)
  bool finite = false;                          // the epipole is not at infinity
  epvh::EpipolarBins bins;
};

// The epipole of the pair (cheap, for every pair in Prepare).
void SetPairEpipole(const Cam& cj, const Eigen::Vector3d& Ci, PairBins& pb) {
  const Eigen::Vector3d E = cj.P * Ci.homogeneous();
  pb.E = E;
  const double scale = std::abs(E.x()) + std::abs(E.y()) + std::abs(E.z());
  pb.finite = std::abs(E.z()) > 1e-12 * scale;
}

// The epipolar index of a pair with a finite epipole (by the first ray that
// needs it, Hull::ViewingEdges).
void BuildPairBins(const Cam& cj, PairBins& pb, std::atomic<size_t>& collinear) {
  if (!pb.finite) return;
  size_t on_line = 0;
  epvh::BuildEpipolarBins(cj.pts, cj.next_local, cj.face_begin, pb.E.head<2>() / pb.E.z(), pb.bins, on_line,
                          &cj.pts_box);
  if (on_line) collinear.fetch_add(on_line, std::memory_order_relaxed);
}

struct Bound {
  double t;
  uint32_t gen;  // kNone: the camera centre (t = 0) or infinity
};
struct Interval {
  Bound lo, hi;
};
// Viewing edges of one ray: most rays have one or two, stored inline (no
// allocation per ray); the rest spill into `more`.
struct RayOut {
  std::array<Interval, 2> first;
  uint8_t nfirst = 0, centre = 0, unbounded = 0;
  std::vector<Interval> more;
  void Add(const Interval& iv) {
    if (nfirst < first.size()) {
      first[nfirst++] = iv;
    } else {
      more.push_back(iv);
    }
  }
  template <typename Fn>
  void ForEach(Fn&& fn) const {
    for (uint8_t i = 0; i < nfirst; ++i) fn(first[i]);
    for (const Interval& iv : more) fn(iv);
  }
};

struct RayCrossing {
  double t;
  uint32_t gen;
  bool entering;
};

// Sorted generator triple packed in 64 bits (21 bits per face id).
using Key = uint64_t;
inline Key MakeKey(uint32_t a, uint32_t b, uint32_t c) {
  if (a > b) std::swap(a, b);
  if (b > c) std::swap(b, c);
  if (a > b) std::swap(a, b);
  return (uint64_t(a) << 42) | (uint64_t(b) << 21) | uint64_t(c);
}
inline std::array<uint32_t, 3> KeyGens(Key k) {
  return {uint32_t(k >> 42), uint32_t((k >> 21) & 0x1FFFFF), uint32_t(k & 0x1FFFFF)};
}
constexpr uint32_t kMaxFaces = 1u << 21;

// Vertex index by generator key: open addressing with linear probing in one
// flat table (no allocation per vertex, unlike a node-based map). The all-ones
// key cannot occur (its three generators would be equal).
class KeyIndex {
 public:
  void Reserve(size_t n) {
    size_t cap = 64;
    while (cap < 2 * n) cap *= 2;
    if (cap > keys_.size()) Rehash(cap);
  }
  // Index stored for `key`, or -1.
  int32_t Find(Key key) const {
    if (keys_.empty()) return -1;
    for (size_t i = Slot(key);; i = (i + 1) & mask_) {
      if (keys_[i] == key) return vals_[i];
      if (keys_[i] == kEmpty) return -1;
    }
  }
  // Inserts key → value unless present; returns the stored value.
  int32_t FindOrInsert(Key key, int32_t value, bool& inserted) {
    if (2 * (size_ + 1) > keys_.size()) Rehash(std::max<size_t>(64, 2 * keys_.size()));
    for (size_t i = Slot(key);; i = (i + 1) & mask_) {
      if (keys_[i] == key) {
        inserted = false;
        return vals_[i];
      }
      if (keys_[i] == kEmpty) {
        keys_[i] = key;
        vals_[i] = value;
        ++size_;
        inserted = true;
        return value;
      }
    }
  }

 private:
  static constexpr Key kEmpty = ~Key(0);
  size_t Slot(Key key) const { return size_t((key * 0x9E3779B97F4A7C15ull) >> shift_); }
  void Rehash(size_t cap) {
    std::vector<Key> keys(cap, kEmpty);
    std::vector<int32_t> vals(cap, -1);
    keys.swap(keys_);
    vals.swap(vals_);
    mask_ = cap - 1;
    shift_ = 64 - __builtin_ctzll(cap);
    size_ = 0;
    for (size_t i = 0; i < keys.size(); ++i) {
      if (keys[i] == kEmpty) continue;
      bool inserted;
      FindOrInsert(keys[i], vals[i], inserted);
    }
  }
  std::vector<Key> keys_;
  std::vector<int32_t> vals_;
  size_t mask_ = 0, size_ = 0;
  int shift_ = 64;
};

struct Vertex {
  std::array<uint32_t, 3> gens;       // sorted
  std::array<int32_t, 3> nbr{-1, -1, -1};  // nbr[q]: neighbour along the line of the gens other than gens[q]
  Eigen::Vector3d x;
};
constexpr int32_t kFailed = -2;

// A camera whose cone can end walks, laid out for Hull::Walk's exit test:
// P's rows 0 and 1 interleaved per column (the image x and y of a point two at
// a time), row 2, and the constants of its EdgeGrid's empty-cell test.
struct ClipCam {
  __m128d Pxy[4];  // column j: (P(0, j), P(1, j))
  __m128d origin;  // (grid.x0, grid.y0)
  __m128d inv_cell;
  double Pz[4];
  double nxd = 0, nyd = 0;
  const uint8_t* clear = nullptr;
  int nx = 0;
  uint32_t cam = 0;
  bool complement = false;
};

struct WalkTask {
  int32_t v;
  int q;
};

struct WalkResult {
  bool ok = false;
  int failure = 0;  // 1 parallel, 2 unbounded, 3 centre
  Key key = 0;
  Eigen::Vector3d x;
};

class Hull {
 public:
  Hull(const std::vector<EpvhView>& views, const EpvhOptions& opt) : views_(views), opt_(opt) {}

  EpvhResult Run();

 private:
  void Prepare();
  void ViewingEdges();
  void Walks();
  void MergeWalks(const std::vector<WalkTask>& tasks, const std::vector<WalkResult>& results,
                  std::vector<WalkTask>& next_tasks);
  void Faces();
  void DropPhantoms();
  WalkResult Walk(const Vertex& v, int q) const;
  bool SameCam(uint32_t a, uint32_t b) const { return faces_[a].cam == faces_[b].cam; }
  // Face `a`'s side of the contour vertex it shares with adjacent face `c` is convex.
  bool ConvexBetween(uint32_t a, uint32_t c) const {
    return faces_[a].prev == c ? faces_[a].convex_start : faces_[c].convex_start;
  }
  int32_t FindOrAdd(Key key, const Eigen::Vector3d& x, bool& created);
  std::string Describe(Key k) const {
    std::ostringstream os;
    for (uint32_t g : KeyGens(k)) os << g << "(c" << faces_[g].cam << ") ";
    return os.str();
  }
  void DebugConflict(const char* what, int32_t v, int q, Key found) const {
    auto log = Log("recon");
    if (!log->should_log(spdlog::level::trace)) return;
    const Vertex& V = verts_[v];
    const Key vk = MakeKey(V.gens[0], V.gens[1], V.gens[2]);
    const int32_t fi = index_.Find(found);
    const Eigen::Vector3d fx = fi >= 0 ? verts_[fi].x : Eigen::Vector3d::Zero();
    log->trace("at ({:.6f} {:.6f} {:.6f}) -> ({:.6f} {:.6f} {:.6f})", V.x.x(), V.x.y(), V.x.z(), fx.x(), fx.y(), fx.z());
    log->trace("conflict {}: from {} slot {} (excl {}) found {}; linked {}", what, Describe(vk), q, V.gens[q],
               Describe(found), V.nbr[q] >= 0 ? Describe(MakeKey(verts_[V.nbr[q]].gens[0], verts_[V.nbr[q]].gens[1], verts_[V.nbr[q]].gens[2])) : std::string("-"));
  }

  const std::vector<EpvhView>& views_;
  const EpvhOptions& opt_;
  std::vector<Cam> cams_;
  std::vector<Face> faces_;
  std::vector<PairBins> bins_;  // [i * N + j]
  // bins_[ij].bins is built once, by the first ray of camera i that needs it.
  std::unique_ptr<std::once_flag[]> bins_once_;
  std::vector<uint32_t> clip_cams_;  // used cameras with faces: the cones a walk can leave
  std::vector<ClipCam> clip_;        // clip_cams_ laid out for Walk (built by Walks)
  // [i * N + k]: the order in which the rays of camera i are clipped by the
  // other cameras, closest viewing directions first.
  std::vector<uint32_t> ray_order_;
  std::vector<Vertex> verts_;
  KeyIndex index_;
  Eigen::Vector3d box_lo_, box_hi_;
  TriangleMesh mesh_;
  EpvhSummary s_;
  std::atomic<size_t> collinear_{0}, parallel_{0};
};

int32_t Hull::FindOrAdd(Key key, const Eigen::Vector3d& x, bool& created) {
  bool inserted;
  const int32_t id = index_.FindOrInsert(key, int32_t(verts_.size()), inserted);
  created = inserted;
  if (inserted) {
    Vertex v;
    v.gens = KeyGens(key);
    v.x = x;
    verts_.push_back(v);
  }
  return id;
}

void Hull::Prepare() {
  const size_t n = views_.size();
  cams_.resize(n);
  s_.cameras = n;
  for (size_t c = 0; c < n; ++c) {
    const EpvhView& view = views_[c];
    Cam& cam = cams_[c];
    cam.camera = &view.camera;
    cam.R = view.camera.cam_from_world.rotation;
    cam.Kinv = view.camera.K.inverse();
    cam.C = view.camera.Center();
    cam.axis = cam.R.transpose().col(2);
    cam.P = view.camera.K * view.camera.cam_from_world.ToMatrix();
    cam.face_begin = cam.face_end = uint32_t(faces_.size());
    s_.contour_vertices += VertexCount(view.silhouette);
    if (VertexCount(view.silhouette) == 0) ++s_.empty_views;
    // The rings this view's cone is made of (border semantics: recon/view_cone.h).
    ViewCone cone = BuildViewCone(view.camera, view.silhouette, uint32_t(c), uint32_t(faces_.size()), opt_);
    s_.border_edges += cone.border_edges;
    s_.invalid_holes += cone.invalid_holes;
    cam.used = cone.constrains;
    cam.complement = cone.constrains && cone.complement;
    s_.complement_views += cam.complement;
    for (const Ring& clean : cone.rings) {
      const uint32_t first = uint32_t(faces_.size());
      const uint32_t cnt = uint32_t(clean.size());
      for (uint32_t k = 0; k < cnt; ++k) {
        Face F;
        F.cam = uint32_t(c);
        F.prev = first + (k + cnt - 1) % cnt;
        F.next = first + (k + 1) % cnt;
        F.a = clean[k];
        F.b = clean[(k + 1) % cnt];
        const Eigen::Vector2d& pa = clean[(k + cnt - 1) % cnt];
        F.convex_start = Orient2dSign(pa, F.a, F.b) > 0;
        // Plane through C, a and b; outward = away from the foreground, which
        // lies on the left of a → b (positive orientation, core/polygon.h).
        const Eigen::Vector3d da = cam.Direction(F.a), db = cam.Direction(F.b);
        Eigen::Vector3d nrm = da.cross(db);
        const Eigen::Vector2d e = F.b - F.a;
        const Eigen::Vector2d inside = 0.5 * (F.a + F.b) + Eigen::Vector2d(-e.y(), e.x());
        if (nrm.dot(cam.Direction(inside)) > 0) nrm = -nrm;
        const double len = nrm.norm();
        F.n = len > 0 ? Eigen::Vector3d(nrm / len) : nrm;
        F.d = -F.n.dot(cam.C);
        faces_.push_back(F);
      }
    }
    cam.face_end = uint32_t(faces_.size());
  }
  s_.cone_faces = faces_.size();
  for (uint32_t c = 0; c < n; ++c) {
    if (cams_[c].used && cams_[c].face_begin != cams_[c].face_end) clip_cams_.push_back(c);
  }
  // A ray outside the hull dies at the first cone that excludes it. Rays that
  // die graze the object near camera i's rim, which the cameras beside i see
  // almost the same way, so those cut most: cameras with the closest viewing
  // directions come first (measured on dino-sparse: 14 % fewer instructions
  // in the viewing edges than index order; the most oblique first cost 8 %
  // more). The result does not depend on the order (an intersection of
  // intervals), except which generator bounds an edge at an exact tie.
  ray_order_.resize(n * n);
  for (size_t i = 0; i < n; ++i) {
    uint32_t* o = ray_order_.data() + i * n;
    for (uint32_t j = 0; j < n; ++j) o[j] = j;
    std::stable_sort(o, o + n, [&](uint32_t a, uint32_t b) {
      return std::abs(cams_[i].axis.dot(cams_[a].axis)) > std::abs(cams_[i].axis.dot(cams_[b].axis));
    });
  }
  for (Cam& c : cams_) {
    s_.cameras_used += c.used;
    c.pts.resize(c.face_end - c.face_begin);
    c.next_local.resize(c.face_end - c.face_begin);
    for (uint32_t f = c.face_begin; f < c.face_end; ++f) {
      c.pts[f - c.face_begin] = faces_[f].a;
      c.next_local[f - c.face_begin] = faces_[f].next - c.face_begin;
    }
    c.pts_box = {kInf, kInf, -kInf, -kInf};
    for (const Eigen::Vector2d& p : c.pts) {
      c.pts_box = {std::min(c.pts_box[0], p.x()), std::min(c.pts_box[1], p.y()), std::max(c.pts_box[2], p.x()),
                   std::max(c.pts_box[3], p.y())};
    }
  }
  bins_.resize(n * n);
  bins_once_ = std::make_unique<std::once_flag[]>(n * n);
  for (size_t ij = 0; ij < n * n; ++ij) {
    const size_t i = ij / n, j = ij % n;
    if (i == j || !cams_[i].used || !cams_[j].used || cams_[i].face_begin == cams_[i].face_end) continue;
    SetPairEpipole(cams_[j], cams_[i].C, bins_[ij]);
  }
  ParallelFor(opt_.parallel, n, 1, [&](size_t c) {
    BuildGrid(faces_, cams_[c].face_begin, cams_[c].face_end, opt_, cams_[c].grid);
  });
  for (size_t ij = 0; ij < n * n; ++ij) {
    const size_t i = ij / n, j = ij % n;
    if (i != j && cams_[i].used && cams_[j].used && cams_[j].face_begin != cams_[j].face_end && !bins_[ij].finite &&
        cams_[i].face_begin != cams_[i].face_end)
      ++s_.epipole_at_infinity;
  }
}

void Hull::ViewingEdges() {
  const size_t n = cams_.size();
  index_.Reserve(2 * faces_.size());
  verts_.reserve(2 * faces_.size());
  std::vector<RayOut> rays(faces_.size());
  ParallelFor(opt_.parallel, faces_.size(), 64, [&](size_t f) {
    const Face& F = faces_[f];
    const Cam& ci = cams_[F.cam];
    const Eigen::Vector3d D = ci.Direction(F.a);  // ray of the contour vertex at the start of face f
    // Per-thread buffers used through raw pointers and counts (no allocation
    // per ray once warm, no per-element capacity checks): the current pieces
    // of the ray, camera j's inside intervals, their intersection, and j's
    // crossings. Each grows before a step that could overflow it.
    thread_local std::vector<Interval> cur_buf(8), next_buf(8), mine_buf(8);
    thread_local std::vector<RayCrossing> xs_buf(32);
    auto ensure = [](auto& v, size_t k) {
      if (v.size() < k) v.resize(std::max(k, 2 * v.size()));
    };
    Interval* cur = cur_buf.data();
    size_t ncur = 1;
    cur[0] = Interval{{0.0, kNone}, {kInf, kNone}};
    size_t collinear = 0, parallel = 0;
    const Eigen::Vector3d& Ci = ci.C;
    const uint32_t* order = ray_order_.data() + size_t(F.cam) * n;
    for (size_t jj = 0; jj < n && ncur > 0; ++jj) {
      const size_t j = order[jj];
      const Cam& cj = cams_[j];
      if (j == F.cam || !cj.used) continue;
      if (cj.face_begin == cj.face_end) {  // a used view without faces sees nothing: empty cone
        if (cj.complement) continue;         // (a complement cone without faces is everything)
        ncur = 0;
        break;
      }
      const size_t ij = F.cam * n + j;
      const PairBins& pb = bins_[ij];
      const Eigen::Vector3d& E = pb.E;
      const Eigen::Vector3d A = cj.P.leftCols<3>() * D;
      if (E.z() <= 0 && A.z() <= 0) {  // the whole ray is behind camera j
        if (cj.complement) continue;     // which does not see it: inside its cone
        ncur = 0;
        break;
      }
      // The index of j's edges around the epipole, built by the first ray
      // that needs it: pairs no ray reaches (rays that die at earlier
      // cameras, empty or degenerate views) cost nothing. On dino-sparse
      // every pair is needed.
      if (pb.finite) std::call_once(bins_once_[ij], [&] { BuildPairBins(cj, bins_[ij], collinear_); });
      RayCrossing* xs = xs_buf.data();
      size_t nxs = 0;
      // Crossing with the plane of face g (decided to cross the projected ray).
      auto cross = [&](uint32_t g) {
        const Face& G = faces_[g];
        const double nd = G.n.dot(D);
        if (nd == 0) {
          ++parallel;
          return;
        }
        const double t = -G.Eval(Ci) / nd;
        if (!(t > 0) || !(E.z() + t * A.z() > 0)) return;
        xs[nxs++] = {t, g, nd < 0};
      };
      if (pb.finite) {
        const double sgn = E.z() > 0 ? 1.0 : -1.0;
        const Eigen::Vector2d dir2(sgn * (A.x() * E.z() - E.x() * A.z()), sgn * (A.y() * E.z() - E.y() * A.z()));
        if (!(dir2.squaredNorm() > 0)) {  // the ray passes through camera j's centre
          ++collinear;
          ncur = 0;
          break;
        }
        // Candidate edges: one bin of the epipolar index; the crossing test
        // compares the ray's angular key with the edge's (recon/epvh_epipolar.h).
        const epvh::EpipolarBins& eb = pb.bins;
        double key;
        if (eb.Key(dir2, key)) {
          const int b = eb.Bin(key);
          const uint32_t k0 = eb.start[b], k1 = eb.start[b + 1];
          ensure(xs_buf, k1 - k0);
          xs = xs_buf.data();
          for (uint32_t k = k0; k < k1; ++k) {
            const epvh::EpipolarItem& it = eb.items[k];
            if (!epvh::EpipolarBins::Crosses(it, key)) continue;
            // A ray through a vertex (an exact key tie) is counted at the
            // edge it is assigned to (the scan's cost is this loop).
            collinear += (it.ka == key) | (it.kb == key);
            cross(it.face);
          }
        }
      } else {
        // Epipole at infinity: the projected ray is the line through the
        // projections of two of its points; scan every edge.
        const Eigen::Vector3d X1 = Ci + D, X2 = Ci + 2 * D;
        const Eigen::Vector3d h1 = cj.P * X1.homogeneous(), h2 = cj.P * X2.homogeneous();
        if (h1.z() <= 0 || h2.z() <= 0) {
          // (Partly) behind camera j. A complement cone keeps the ray
          // (conservative: this needs the camera centre of i within 1e-12 of
          // j's focal plane).
          if (cj.complement) continue;
          ncur = 0;
          break;
        }
        ensure(xs_buf, cj.face_end - cj.face_begin);
        xs = xs_buf.data();
        const Eigen::Vector2d p1 = h1.head<2>() / h1.z(), p2 = h2.head<2>() / h2.z();
        const Eigen::Vector2d dir2 = (p2 - p1).normalized() * 64.0;
        const Eigen::Vector2d e = p1 - dir2 * 1e6, e2 = e + dir2;
        for (uint32_t g = cj.face_begin; g < cj.face_end; ++g) {
          const Face& G = faces_[g];
          const int sa = Orient2dSign(e, e2, G.a), sb = Orient2dSign(e, e2, G.b);
          if (sa == 0 || sb == 0) ++collinear;
          if ((sa > 0) == (sb > 0)) continue;
          const Eigen::Vector2d ab = G.b - G.a;
          const double den = dir2.x() * ab.y() - dir2.y() * ab.x();
          const double num = (G.a - e).x() * ab.y() - (G.a - e).y() * ab.x();
          if (den == 0 || num / den < 0) continue;  // crossing behind the start of the half-line
          cross(g);
        }
      }
      // A ray crosses a handful of edges per camera: insertion sort (what
      // std::sort does below 16 elements, so ties keep the same order).
      if (nxs <= 16) {
        for (size_t u = 1; u < nxs; ++u) {
          const RayCrossing x = xs[u];
          size_t w = u;
          for (; w > 0 && x.t < xs[w - 1].t; --w) xs[w] = xs[w - 1];
          xs[w] = x;
        }
      } else {
        std::sort(xs, xs + nxs, [](const RayCrossing& a, const RayCrossing& b) { return a.t < b.t; });
      }
      ensure(mine_buf, nxs / 2 + 2);
      Interval* mine = mine_buf.data();
      size_t nmine = 0;
      const Interval whole{{0.0, kNone}, {kInf, kNone}};
      if (nxs == 0 && cj.complement && E.z() <= 0) {
        // No crossing of B_j's cone, and the ray starts behind camera j: the
        // state is continuous through depth 0 (where the projection is at
        // infinity, outside the image), so the whole ray is inside.
        mine[nmine++] = whole;
      } else if (nxs == 0 && pb.finite && E.z() > 0) {
        // No crossing, and the visible part of the ray starts at the epipole:
        // it is wholly inside the rings iff the epipole is (never with sector
        // keys, whose epipole lies outside the vertices' half-plane).
        const bool in_rings = !pb.bins.sector && pb.bins.epipole_inside;
        if (in_rings != cj.complement) mine[nmine++] = whole;
      } else if (nxs == 0) {
        // No crossing: the visible part of the ray is wholly in or out of the
        // silhouette; decide with one point of it.
        const Eigen::Vector3d X = E.z() > 0 ? Eigen::Vector3d(Ci + 1e-9 * D) : Eigen::Vector3d(Ci + 1e9 * D);
        const Eigen::Vector3d h = cj.P * X.homogeneous();
        bool inside = false;
        // The faces of camera j describe its (undistorted, pushed-out) silhouette; test against them.
        if (h.z() > 0) {
          const Eigen::Vector2d p = h.head<2>() / h.z();
          bool in = false;
          for (uint32_t g = cj.face_begin; g < cj.face_end; ++g) {
            const Face& G = faces_[g];
            if ((G.a.y() > p.y()) != (G.b.y() > p.y())) {
              const double x = G.a.x() + (p.y() - G.a.y()) * (G.b.x() - G.a.x()) / (G.b.y() - G.a.y());
              if (p.x() < x) in = !in;
            }
          }
          inside = in;
        }
        if (inside != cj.complement) mine[nmine++] = whole;
      } else {
        bool inside = !xs[0].entering;
        Bound start{0.0, kNone};
        // Past the end of the last piece of cur nothing is kept: the sweep
        // stops at the first crossing beyond it (an interval open there ends
        // at it; cur's bound is the nearer either way).
        const double t_last = cur[ncur - 1].hi.t;
        for (size_t u = 0; u < nxs; ++u) {
          const RayCrossing& x = xs[u];
          if (x.t > t_last) {
            if (inside) mine[nmine++] = {start, {x.t, x.gen}};
            inside = false;
            break;
          }
          if (x.entering) {
            if (!inside) {
              start = {x.t, x.gen};
              inside = true;
            }
          } else if (inside) {
            mine[nmine++] = {start, {x.t, x.gen}};
            inside = false;
          }
        }
        if (inside) mine[nmine++] = {start, {kInf, kNone}};
      }
      // cur ∩ mine
      ensure(next_buf, ncur + nmine);
      Interval* next = next_buf.data();
      size_t nnext = 0, a = 0, b = 0;
      while (a < ncur && b < nmine) {
        const Bound lo = cur[a].lo.t >= mine[b].lo.t ? cur[a].lo : mine[b].lo;
        const Bound hi = cur[a].hi.t <= mine[b].hi.t ? cur[a].hi : mine[b].hi;
        if (lo.t < hi.t) next[nnext++] = {lo, hi};
        if (cur[a].hi.t < mine[b].hi.t) {
          ++a;
        } else {
          ++b;
        }
      }
      cur_buf.swap(next_buf);
      cur = cur_buf.data();
      ncur = nnext;
    }
    RayOut& out = rays[f];
    for (size_t u = 0; u < ncur; ++u) {
      const Interval& iv = cur[u];
      if (iv.lo.gen == kNone) {
        out.centre = 1;
        continue;
      }
      if (iv.hi.gen == kNone) {
        out.unbounded = 1;
        continue;
      }
      out.Add(iv);
    }
    if (collinear) collinear_.fetch_add(collinear, std::memory_order_relaxed);
    if (parallel) parallel_.fetch_add(parallel, std::memory_order_relaxed);
  });
  // Merge in face order (deterministic).
  box_lo_ = Eigen::Vector3d::Constant(kInf);
  box_hi_ = Eigen::Vector3d::Constant(-kInf);
  for (uint32_t f = 0; f < faces_.size(); ++f) {
    const RayOut& r = rays[f];
    s_.centre_inside_rays += r.centre;
    s_.unbounded_rays += r.unbounded;
    if (r.nfirst == 0) continue;
    const Face& F = faces_[f];
    const Cam& ci = cams_[F.cam];
    const Eigen::Vector3d D = ci.Direction(F.a);
    r.ForEach([&](const Interval& iv) {
      bool c0, c1;
      const Key k0 = MakeKey(F.prev, uint32_t(f), iv.lo.gen), k1 = MakeKey(F.prev, uint32_t(f), iv.hi.gen);
      if (k0 == k1) return;
      const int32_t v0 = FindOrAdd(k0, ci.C + iv.lo.t * D, c0);
      const int32_t v1 = FindOrAdd(k1, ci.C + iv.hi.t * D, c1);
      // The ray slot is the one whose excluded generator is the other camera's face.
      auto slot = [&](int32_t v, uint32_t g) {
        const auto& gs = verts_[v].gens;
        return gs[0] == g ? 0 : gs[1] == g ? 1 : 2;
      };
      const int q0 = slot(v0, iv.lo.gen), q1 = slot(v1, iv.hi.gen);
      if (verts_[v0].nbr[q0] != -1 || verts_[v1].nbr[q1] != -1) {
        ++s_.walk_conflicts;
        return;
      }
      verts_[v0].nbr[q0] = v1;
      verts_[v1].nbr[q1] = v0;
      ++s_.viewing_edges;
      for (const auto& x : {verts_[v0].x, verts_[v1].x}) {
        box_lo_ = box_lo_.cwiseMin(x);
        box_hi_ = box_hi_.cwiseMax(x);
      }
    });
  }
  if (s_.viewing_edges > 0) {
    const Eigen::Vector3d c = 0.5 * (box_lo_ + box_hi_);
    // The viewing edges do not bound the hull (triple points can lie outside
    // their box, and a small fragment may have a single viewing edge), so the
    // bound is generous: the scaled box, and at least the rig's extent.
    double rig = 0;
    for (const Cam& cam : cams_) {
      if (cam.used) rig = std::max(rig, (cam.C - c).cwiseAbs().maxCoeff());
    }
    const Eigen::Vector3d h = (0.5 * opt_.walk_bound_scale * (box_hi_ - box_lo_))
                                  .cwiseMax(Eigen::Vector3d::Constant(rig))
                                  .cwiseMax(Eigen::Vector3d::Constant(1e-9));
    box_lo_ = c - h;
    box_hi_ = c + h;
  }
}

WalkResult Hull::Walk(const Vertex& v, int q) const {
  WalkResult res;
  const uint32_t c = v.gens[q], a = v.gens[(q + 1) % 3], b = v.gens[(q + 2) % 3];
  const Face &Fa = faces_[a], &Fb = faces_[b], &Fc = faces_[c];
  Eigen::Vector3d dir = Fa.n.cross(Fb.n);
  const double dl = dir.norm();
  if (!(dl > 1e-12)) {
    res.failure = 1;
    return res;
  }
  dir /= dl;
  // Which way along the line: see the header and the comments at each case.
  bool want_inside_c = true;  // n_c · dir < 0
  if (SameCam(a, b)) {
    want_inside_c = true;  // the viewing ray, towards the inside of the other camera's cone
  } else if (SameCam(c, a)) {
    want_inside_c = ConvexBetween(a, c);  // along face a away from the contour vertex it shares with c
  } else if (SameCam(c, b)) {
    want_inside_c = ConvexBetween(b, c);
  }
  const double nc = Fc.n.dot(dir);
  if (nc == 0) {
    res.failure = 1;
    return res;
  }
  if ((nc < 0) != want_inside_c) dir = -dir;

  // Bounds: the scaled box of the viewing edges.
  double t_end = kInf;
  for (int k = 0; k < 3; ++k) {
    if (dir[k] > 0) t_end = std::min(t_end, (box_hi_[k] - v.x[k]) / dir[k]);
    if (dir[k] < 0) t_end = std::min(t_end, (box_lo_[k] - v.x[k]) / dir[k]);
  }
  if (!(t_end > 0)) {
    res.failure = 2;
    return res;
  }
  uint32_t best = kNone;
  int failure_if_none = 2;
  if (!SameCam(a, b)) {
    // Extent events: the line leaves the wedge of face a or b through the ray
    // of one of its end vertices; the neighbouring face takes over.
    for (uint32_t x : {a, b}) {
      const Face& Fx = faces_[x];
      const Cam& cx = cams_[Fx.cam];
      for (uint32_t y : {Fx.prev, Fx.next}) {
        if (y == c) continue;
        const Face& Fy = faces_[y];
        const double den = Fy.n.dot(dir);
        if (den == 0) continue;
        const double t = -Fy.Eval(v.x) / den;
        if (!(t > 0) || !(t < t_end)) continue;
        if (!((v.x + t * dir - cx.C).dot(cx.axis) > 0)) continue;  // the back half of the ray's line
        t_end = t;
        best = y;
      }
    }
  } else {
    const Cam& ci = cams_[Fa.cam];
    const double towards = (ci.C - v.x).dot(dir);
    if (towards > 0 && towards < t_end) {
      t_end = towards;
      failure_if_none = 3;
    }
  }
  // Exit events: the line leaves the cone of another camera k. The
  // projections are computed two coordinates at a time (SSE2) with the same
  // operations in the same order as P.leftCols<3>() * x + P.col(3), so p0, p1
  // and every predicate below are bit-identical to the plain Eigen form; the
  // empty-cell test is EdgeGrid::SegmentClear's with the grid's constants
  // kept beside the matrix (one cache line per camera).
  const __m128d vx = _mm_set1_pd(v.x.x()), vy = _mm_set1_pd(v.x.y()), vz = _mm_set1_pd(v.x.z());
  const __m128d dx = _mm_set1_pd(dir.x()), dy = _mm_set1_pd(dir.y()), dz = _mm_set1_pd(dir.z());
  for (const ClipCam& cc : clip_) {
    const uint32_t k = cc.cam;
    if (k == Fa.cam || k == Fb.cam) continue;
    const double h0z = ((cc.Pz[0] * v.x.x() + cc.Pz[1] * v.x.y()) + cc.Pz[2] * v.x.z()) + cc.Pz[3];
    if (!cc.complement && !(h0z > 0)) continue;  // numerically outside cone k already
    const double hdz = (cc.Pz[0] * dir.x() + cc.Pz[1] * dir.y()) + cc.Pz[2] * dir.z();
    const __m128d h0xy = _mm_add_pd(
        _mm_add_pd(_mm_add_pd(_mm_mul_pd(cc.Pxy[0], vx), _mm_mul_pd(cc.Pxy[1], vy)), _mm_mul_pd(cc.Pxy[2], vz)),
        cc.Pxy[3]);
    const __m128d hdxy =
        _mm_add_pd(_mm_add_pd(_mm_mul_pd(cc.Pxy[0], dx), _mm_mul_pd(cc.Pxy[1], dy)), _mm_mul_pd(cc.Pxy[2], dz));
    const Cam& ck = cams_[k];
    Eigen::Vector2d p0, p1;
    if (cc.complement) {
      // Only the part of the walk camera k sees can leave its cone: clip it to
      // the pyramid over k's grid box (which holds every face of k), so it may
      // start behind the camera or beyond the image (both inside the cone).
      const Eigen::Vector3d h0(_mm_cvtsd_f64(h0xy), _mm_cvtsd_f64(_mm_unpackhi_pd(h0xy, h0xy)), h0z);
      const Eigen::Vector3d hd(_mm_cvtsd_f64(hdxy), _mm_cvtsd_f64(_mm_unpackhi_pd(hdxy, hdxy)), hdz);
      if (!ClipToPyramid(h0, hd, ck.grid, t_end, p0, p1)) continue;
      // Fast path: the projected walk stays in empty cells, crosses nothing.
      if (ck.grid.SegmentClear(p0, p1)) continue;
    } else {
      double t1 = t_end;
      double z1 = h0z + t1 * hdz;
      if (!(z1 > 1e-6 * h0z)) {
        t1 = (1e-6 * h0z - h0z) / hdz;
        z1 = 1e-6 * h0z;
      }
      const __m128d q0 = _mm_div_pd(h0xy, _mm_set1_pd(h0z));
      const __m128d q1 = _mm_div_pd(_mm_add_pd(h0xy, _mm_mul_pd(_mm_set1_pd(t1), hdxy)), _mm_set1_pd(z1));
      // EdgeGrid::SegmentClear(p0, p1), inline.
      const __m128d f0 = _mm_mul_pd(_mm_sub_pd(q0, cc.origin), cc.inv_cell);
      const double fx0 = _mm_cvtsd_f64(f0), fy0 = _mm_cvtsd_f64(_mm_unpackhi_pd(f0, f0));
      if (fx0 >= 0 && fy0 >= 0 && fx0 < cc.nxd && fy0 < cc.nyd) {
        const int cx = int(fx0), cy = int(fy0);
        const int d = cc.clear[size_t(cy) * cc.nx + cx];
        if (d != 0) {
          constexpr double kMargin = 1e-9;
          const __m128d f1 = _mm_mul_pd(_mm_sub_pd(q1, cc.origin), cc.inv_cell);
          const double fx1 = _mm_cvtsd_f64(f1), fy1 = _mm_cvtsd_f64(_mm_unpackhi_pd(f1, f1));
          if (fx1 > cx - d + 1 + kMargin && fx1 < cx + d - kMargin && fy1 > cy - d + 1 + kMargin &&
              fy1 < cy + d - kMargin)
            continue;
        }
      }
      p0 = Eigen::Vector2d(_mm_cvtsd_f64(q0), _mm_cvtsd_f64(_mm_unpackhi_pd(q0, q0)));
      p1 = Eigen::Vector2d(_mm_cvtsd_f64(q1), _mm_cvtsd_f64(_mm_unpackhi_pd(q1, q1)));
    }
    ck.grid.ForCellsAlong(p0, p1, [&](int cell) {
      for (uint32_t i = ck.grid.start[cell]; i < ck.grid.start[cell + 1]; ++i) {
        const uint32_t h = ck.grid.items[i];
        if (h == v.gens[0] || h == v.gens[1] || h == v.gens[2]) continue;
        const Face& Fh = faces_[h];
        // All conditions must hold; the cheap 3D ones (the plane is crossed
        // outwards, nearer than the best so far) reject most candidates before
        // the exact 2D segment crossing is decided.
        const double den = Fh.n.dot(dir);
        if (!(den > 0)) continue;  // leaving the cone means crossing to the outer side
        const double t = -Fh.Eval(v.x) / den;
        if (!(t > 0) || !(t < t_end)) continue;
        const int o1 = Orient2dSign(p0, p1, Fh.a), o2 = Orient2dSign(p0, p1, Fh.b);
        if ((o1 > 0) == (o2 > 0)) continue;
        if (Orient2dSign(Fh.a, Fh.b, p0) <= 0 || Orient2dSign(Fh.a, Fh.b, p1) > 0) continue;
        t_end = t;
        best = h;
      }
    });
  }
  if (best == kNone) {
    res.failure = failure_if_none;
    return res;
  }
  res.ok = true;
  res.key = MakeKey(a, b, best);
  res.x = v.x + t_end * dir;
  return res;
}

void Hull::Walks() {
  using Task = WalkTask;
  clip_.clear();
  clip_.reserve(clip_cams_.size());
  for (const uint32_t k : clip_cams_) {
    const Cam& ck = cams_[k];
    const EdgeGrid& g = ck.grid;
    ClipCam cc;
    for (int j = 0; j < 4; ++j) {
      cc.Pxy[j] = _mm_set_pd(ck.P(1, j), ck.P(0, j));
      cc.Pz[j] = ck.P(2, j);
    }
    cc.origin = _mm_set_pd(g.y0, g.x0);
    cc.inv_cell = _mm_set1_pd(g.inv_cell);
    cc.nx = g.nx;
    cc.nxd = g.nx;
    cc.nyd = g.ny;
    cc.clear = g.clear.data();
    cc.cam = k;
    cc.complement = ck.complement;
    clip_.push_back(cc);
  }
  std::vector<Task> tasks;
  for (int32_t v = 0; v < int32_t(verts_.size()); ++v) {
    for (int q = 0; q < 3; ++q) {
      if (verts_[v].nbr[q] == -1) tasks.push_back({v, q});
    }
  }
  std::vector<WalkResult> results;
  std::vector<Task> next_tasks;
  while (!tasks.empty()) {
    ++s_.walk_rounds;
    // Most edges join two already known vertices, and would be walked from
    // both ends if a round ran all at once. Rounds run in chunks, each merged
    // before the next starts, so a chunk skips the slots earlier chunks linked
    // (deterministic: chunk boundaries depend on the task list only).
    // Chunks are strided (chunk c holds tasks c, c + chunks, ...): the two ends
    // of an edge are nearby vertices, usually adjacent in the task list, so
    // strides put them in different chunks and the second is skipped.
    const size_t chunks = std::clamp<size_t>(tasks.size() / 512, 1, 32);
    next_tasks.clear();
    std::vector<Task> todo;
    for (size_t c0 = 0; c0 < chunks; ++c0) {
      todo.clear();
      for (size_t i = c0; i < tasks.size(); i += chunks) {
        if (verts_[tasks[i].v].nbr[tasks[i].q] == -1) todo.push_back(tasks[i]);
      }
      s_.walks += todo.size();
      results.assign(todo.size(), WalkResult{});
      ParallelFor(opt_.parallel, todo.size(), 32, [&](size_t i) { results[i] = Walk(verts_[todo[i].v], todo[i].q); });
      MergeWalks(todo, results, next_tasks);
    }
    tasks.swap(next_tasks);
  }
}

void Hull::MergeWalks(const std::vector<WalkTask>& tasks, const std::vector<WalkResult>& results,
                      std::vector<WalkTask>& next_tasks) {
  using Task = WalkTask;
  {
    for (size_t i = 0; i < tasks.size(); ++i) {
      const Task t = tasks[i];
      const WalkResult& r = results[i];
      if (verts_[t.v].nbr[t.q] != -1) {
        // Already linked by the walk from the other end in this round.
        if (r.ok && verts_[t.v].nbr[t.q] >= 0) {
          const int32_t found = index_.Find(r.key);
          if (found < 0 || found != verts_[t.v].nbr[t.q]) {
            ++s_.walk_conflicts;
            DebugConflict("reverse-walk", t.v, t.q, r.key);
          }
        }
        continue;
      }
      if (!r.ok) {
        if (r.failure == 1) ++s_.parallel_faces;
        if (r.failure == 2) ++s_.unbounded_walks;
        if (r.failure == 3) ++s_.centre_inside_rays;
        verts_[t.v].nbr[t.q] = kFailed;
        continue;
      }
      const uint32_t excluded = verts_[t.v].gens[t.q];
      bool created;
      const int32_t w = FindOrAdd(r.key, r.x, created);

      // The slot of w on the same line: its excluded generator is the new one.
      const auto& vg = verts_[t.v].gens;
      const auto& wg = verts_[w].gens;
      int qw = -1;
      for (int k = 0; k < 3; ++k) {
        if (wg[k] != vg[(t.q + 1) % 3] && wg[k] != vg[(t.q + 2) % 3]) qw = k;
      }
      (void)excluded;
      if (qw < 0 || w == t.v) {
        ++s_.walk_conflicts;
        verts_[t.v].nbr[t.q] = kFailed;
        continue;
      }
      if (verts_[w].nbr[qw] != -1) {
        if (verts_[w].nbr[qw] != t.v) {
          ++s_.walk_conflicts;
          DebugConflict("target-slot-taken", t.v, t.q, r.key);
          verts_[t.v].nbr[t.q] = kFailed;
        } else {
          verts_[t.v].nbr[t.q] = w;
        }
        continue;
      }
      verts_[t.v].nbr[t.q] = w;
      verts_[w].nbr[qw] = t.v;
      if (created) {
        for (int k = 0; k < 3; ++k) {
          if (verts_[w].nbr[k] == -1) next_tasks.push_back({w, k});
        }
      }
    }
  }
}

void Hull::Faces() {
  const size_t nv = verts_.size();
  // Vertices of each face (CSR).
  std::vector<uint32_t> start(faces_.size() + 1, 0), items(nv * 3);
  for (const Vertex& v : verts_) {
    for (uint32_t g : v.gens) ++start[g + 1];
  }
  for (size_t i = 1; i < start.size(); ++i) start[i] += start[i - 1];
  {
    std::vector<uint32_t> fill(start.begin(), start.end() - 1);
    for (uint32_t i = 0; i < nv; ++i) {
      for (uint32_t g : verts_[i].gens) items[fill[g]++] = i;
    }
  }
  // Faces in fixed chunks, each with its own output (deterministic order, no
  // allocation per face); working memory per thread.
  constexpr size_t kChunk = 64;
  struct ChunkOut {
    std::vector<Triangle> tris;
    size_t open = 0, forced = 0, polygons = 0;
  };
  const size_t nchunks = (faces_.size() + kChunk - 1) / kChunk;
  std::vector<ChunkOut> outs(nchunks);
  std::vector<uint8_t> seen(3 * nv, 0);
  struct Scratch {
    std::vector<uint32_t> loop_verts, loop_other, loop_start, ring_start, ids;
    std::vector<Eigen::Vector2d> pts2, poly_pts;
    std::vector<double> areas;
    std::vector<size_t> outers, holes;
    std::vector<int> hole_owner;
    std::vector<std::array<int, 3>> tris;
    TriangulationScratch tri;
  };
  ParallelFor(opt_.parallel, nchunks, 1, [&](size_t chunk) {
    thread_local Scratch sc;
    ChunkOut& out = outs[chunk];
    for (size_t f = chunk * kChunk; f < std::min(faces_.size(), (chunk + 1) * kChunk); ++f) {
      const uint32_t b = start[f], e = start[f + 1];
      if (e - b < 3) continue;
      const Face& F = faces_[f];
      // In-face neighbours of vertex v: (neighbour, other generator of that edge).
      auto in_face = [&](uint32_t v, std::array<std::pair<int32_t, uint32_t>, 2>& nb) {
        const Vertex& V = verts_[v];
        const int qf = V.gens[0] == f ? 0 : V.gens[1] == f ? 1 : 2;
        const int q1 = (qf + 1) % 3, q2 = (qf + 2) % 3;
        nb[0] = {V.nbr[q1], V.gens[q2]};  // slot q1 excludes gens[q1]: line (f, gens[q2])
        nb[1] = {V.nbr[q2], V.gens[q1]};
      };
      // A vertex's slot of face f (the index of f among its generators), -1
      // when f is not one of them. seen[3 v + slot]: the vertex is on a traced
      // cycle of face f; each (vertex, slot) belongs to one face, so the
      // threads tracing different faces write different bytes. (The CSR lists
      // each face's vertices in ascending order already.)
      auto slot_of = [&](uint32_t v) -> int {
        const auto& g = verts_[v].gens;
        return g[0] == f ? 0 : g[1] == f ? 1 : g[2] == f ? 2 : -1;
      };
      // Boundary cycles, back to back: loop l is loop_verts[loop_start[l] .. loop_start[l + 1]).
      sc.loop_verts.clear();
      sc.loop_start.assign(1, 0);
      for (uint32_t s0 = b; s0 < e; ++s0) {
        const uint32_t v0 = items[s0];
        uint8_t& seen0 = seen[3 * size_t(v0) + slot_of(v0)];
        if (seen0) continue;
        const size_t first = sc.loop_verts.size();
        sc.loop_other.clear();  // other generator of edge verts[k] → verts[k+1]
        std::array<std::pair<int32_t, uint32_t>, 2> nb;
        uint32_t cur = v0;
        in_face(cur, nb);
        seen0 = 1;
        int32_t nxt = nb[0].first;
        uint32_t line = nb[0].second;
        bool ok = true;
        sc.loop_verts.push_back(cur);
        while (true) {
          if (nxt < 0) {
            ok = false;
            break;
          }
          sc.loop_other.push_back(line);
          std::array<std::pair<int32_t, uint32_t>, 2> wb;
          in_face(uint32_t(nxt), wb);
          int back = wb[0].second == line ? 0 : wb[1].second == line ? 1 : -1;
          if (back < 0 || wb[back].first != int32_t(cur)) {
            ok = false;
            break;
          }
          if (uint32_t(nxt) == v0) break;
          const int li = slot_of(uint32_t(nxt));
          if (li < 0 || seen[3 * size_t(nxt) + li]) {
            ok = false;
            break;
          }
          seen[3 * size_t(nxt) + li] = 1;
          sc.loop_verts.push_back(uint32_t(nxt));
          cur = uint32_t(nxt);
          nxt = wb[1 - back].first;
          line = wb[1 - back].second;
        }
        const size_t m = sc.loop_verts.size() - first;
        if (!ok || m < 3) {
          ++out.open;
          sc.loop_verts.resize(first);
          continue;
        }
        // Orientation: counter-clockwise seen from outside when the face lies on
        // the left of every edge, i.e. on the side of the neighbouring face's plane
        // the hull occupies (inside it, or outside at a reflex contour vertex).
        const uint32_t* lv = sc.loop_verts.data() + first;
        double vote = 0;
        for (size_t k = 0; k < m; ++k) {
          const Eigen::Vector3d& p = verts_[lv[k]].x;
          const Eigen::Vector3d& q = verts_[lv[(k + 1) % m]].x;
          const uint32_t g = sc.loop_other[k];
          const Eigen::Vector3d left = F.n.cross(q - p);
          const double side = faces_[g].n.dot(left);
          const bool want_inside = SameCam(uint32_t(f), g) ? ConvexBetween(uint32_t(f), g) : true;
          vote += (side < 0) == want_inside ? 1 : -1;
        }
        if (vote < 0) std::reverse(sc.loop_verts.begin() + first, sc.loop_verts.end());
        sc.loop_start.push_back(uint32_t(sc.loop_verts.size()));
      }
      const size_t nloops = sc.loop_start.size() - 1;
      if (nloops == 0) continue;
      // 2D coordinates in the face plane, orientation preserved (drop the
      // dominant axis of the outward normal).
      int ax = 0;
      for (int k = 1; k < 3; ++k) {
        if (std::abs(F.n[k]) > std::abs(F.n[ax])) ax = k;
      }
      int u = (ax + 1) % 3, w = (ax + 2) % 3;
      if (F.n[ax] < 0) std::swap(u, w);
      sc.pts2.clear();
      for (uint32_t v : sc.loop_verts) sc.pts2.emplace_back(verts_[v].x[u], verts_[v].x[w]);
      auto ring = [&](size_t l) {
        return std::vector<Eigen::Vector2d>(sc.pts2.begin() + sc.loop_start[l], sc.pts2.begin() + sc.loop_start[l + 1]);
      };
      sc.areas.resize(nloops);
      sc.outers.clear();
      sc.holes.clear();
      for (size_t l = 0; l < nloops; ++l) {
        // Shoelace over the loop (as core/polygon.h's SignedArea).
        const Eigen::Vector2d* r = sc.pts2.data() + sc.loop_start[l];
        const size_t m = sc.loop_start[l + 1] - sc.loop_start[l];
        double a = 0;
        for (size_t i = 0, j = m - 1; i < m; j = i++) a += r[j].x() * r[i].y() - r[i].x() * r[j].y();
        sc.areas[l] = 0.5 * a;
        (sc.areas[l] >= 0 ? sc.outers : sc.holes).push_back(l);
      }
      sc.hole_owner.assign(sc.holes.size(), -1);
      for (size_t hi = 0; hi < sc.holes.size(); ++hi) {
        const size_t h = sc.holes[hi];
        const Eigen::Vector2d* rh = sc.pts2.data() + sc.loop_start[h];
        // The smallest outer loop containing the hole (rare: copies are fine here).
        int best = -1;
        for (size_t o = 0; o < sc.outers.size(); ++o) {
          PolygonWithHoles poly;
          poly.outer = ring(sc.outers[o]);
          bool inside = Contains(poly, rh[0]);
          if (!inside) {
            // The first vertex may lie on a shared boundary; try the centroid of an edge.
            inside = Contains(poly, 0.5 * (rh[0] + rh[1]));
          }
          if (inside && (best < 0 || sc.areas[sc.outers[o]] < sc.areas[sc.outers[best]])) best = int(o);
        }
        if (best < 0) ++out.open;  // orphan hole: orientation or nesting failed
        sc.hole_owner[hi] = best;
      }
      for (size_t o = 0; o < sc.outers.size(); ++o) {
        sc.poly_pts.clear();
        sc.ids.clear();
        sc.ring_start.assign(1, 0);
        auto add = [&](size_t l) {
          for (uint32_t i = sc.loop_start[l]; i < sc.loop_start[l + 1]; ++i) {
            sc.poly_pts.push_back(sc.pts2[i]);
            sc.ids.push_back(sc.loop_verts[i]);
          }
          sc.ring_start.push_back(uint32_t(sc.poly_pts.size()));
        };
        add(sc.outers[o]);
        for (size_t hi = 0; hi < sc.holes.size(); ++hi) {
          if (sc.hole_owner[hi] == int(o)) add(sc.holes[hi]);
        }
        TriangulationStats ts;
        sc.tris.clear();
        TriangulateRings(sc.poly_pts.data(), sc.ring_start.data(), sc.ring_start.size() - 1, sc.tri, sc.tris, &ts);
        out.forced += ts.forced_ears;
        ++out.polygons;
        for (const auto& t : sc.tris) {
          out.tris.push_back({VertexId(sc.ids[t[0]]), VertexId(sc.ids[t[1]]), VertexId(sc.ids[t[2]])});
        }
      }
    }
  });
  // Assemble: keep referenced vertices only, in first-use order.
  std::vector<int32_t> remap(nv, -1);
  for (ChunkOut& o : outs) {
    s_.open_loops += o.open;
    s_.forced_ears += o.forced;
    s_.hull_faces += o.polygons;
    for (Triangle& t : o.tris) {
      for (VertexId& id : t) {
        int32_t& r = remap[id.value];
        if (r < 0) {
          r = int32_t(mesh_.positions.size());
          mesh_.positions.push_back(verts_[id.value].x);
        }
        id = VertexId(uint32_t(r));
      }
      mesh_.faces.push_back(t);
    }
  }
}

// Visual hulls can have small phantom components: regions inside every cone
// that hold no object (the silhouettes cannot tell them apart). Components
// whose volume is a tiny fraction of the largest are dropped and counted.
void Hull::DropPhantoms() {
  if (opt_.min_component_volume_ratio <= 0 || mesh_.faces.empty()) return;
  const size_t nv = mesh_.num_vertices();
  std::vector<uint32_t> parent(nv);
  for (uint32_t i = 0; i < nv; ++i) parent[i] = i;
  auto find = [&](uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (const Triangle& t : mesh_.faces) {
    parent[find(t[0].value)] = find(t[1].value);
    parent[find(t[1].value)] = find(t[2].value);
  }
  // Volume per component root (flat arrays: no hashing per triangle).
  std::vector<double> volume(nv, 0.0);
  std::vector<uint8_t> is_root(nv, 0);
  std::vector<uint32_t> roots;
  for (const Triangle& t : mesh_.faces) {
    const auto& a = mesh_.positions[t[0].value];
    const auto& b = mesh_.positions[t[1].value];
    const auto& c = mesh_.positions[t[2].value];
    const uint32_t r = find(t[0].value);
    if (!is_root[r]) {
      is_root[r] = 1;
      roots.push_back(r);
    }
    volume[r] += a.dot(b.cross(c)) / 6.0;
  }
  if (roots.size() < 2) return;
  double largest = 0;
  for (uint32_t r : roots) largest = std::max(largest, std::abs(volume[r]));
  std::vector<uint8_t> keep_root(nv, 0);
  for (uint32_t r : roots) {
    keep_root[r] = std::abs(volume[r]) >= opt_.min_component_volume_ratio * largest;
    s_.dropped_components += !keep_root[r];
  }
  auto keep = [&](uint32_t r) { return keep_root[r] != 0; };
  if (s_.dropped_components == 0) return;
  TriangleMesh kept;
  std::vector<int32_t> remap(nv, -1);
  for (const Triangle& t : mesh_.faces) {
    if (!keep(find(t[0].value))) continue;
    Triangle u;
    for (int k = 0; k < 3; ++k) {
      int32_t& r = remap[t[k].value];
      if (r < 0) {
        r = int32_t(kept.positions.size());
        kept.positions.push_back(mesh_.positions[t[k].value]);
      }
      u[k] = VertexId(uint32_t(r));
    }
    kept.faces.push_back(u);
  }
  mesh_ = std::move(kept);
}

EpvhResult Hull::Run() {
  Stopwatch total;
  Stopwatch w;
  Prepare();
  s_.ms_prepare = w.ElapsedMs();
  if (faces_.size() >= kMaxFaces) {
    s_.warnings.push_back("too many contour vertices (" + std::to_string(faces_.size()) + "); limit 2^21");
    faces_.clear();
  }
  bool any_used = false;
  for (const Cam& c : cams_) any_used |= c.used && c.face_begin != c.face_end;
  if (s_.cameras_used < 2 || !any_used) {
    s_.warnings.push_back("fewer than two views with silhouettes: the hull is unbounded or empty");
  } else {
    w.Reset();
    ViewingEdges();
    s_.ms_viewing_edges = w.ElapsedMs();
    w.Reset();
    Walks();
    s_.ms_walks = w.ElapsedMs();
    w.Reset();
    Faces();
    DropPhantoms();
    if (opt_.free_outside_image) {
      // Cones that free what a camera does not see leave unobserved space in
      // the hull (recon/view_cone.h): components no camera sees are not objects.
      std::vector<Camera> cameras;
      cameras.reserve(views_.size());
      for (const EpvhView& v : views_) cameras.push_back(v.camera);
      s_.unseen_components = DropUnseenComponents(cameras, mesh_);
    }
    s_.ms_faces = w.ElapsedMs();
  }
  s_.collinear_tests = collinear_.load();
  s_.parallel_faces += parallel_.load();
  s_.hull_vertices = verts_.size();
  size_t edge_ends = 0;
  for (const Vertex& v : verts_) {
    for (int q = 0; q < 3; ++q) edge_ends += v.nbr[q] >= 0;
    const uint32_t c0 = faces_[v.gens[0]].cam, c1 = faces_[v.gens[1]].cam, c2 = faces_[v.gens[2]].cam;
    s_.triple_points += c0 != c1 && c1 != c2 && c0 != c2;
  }
  s_.hull_edges = edge_ends / 2;
  w.Reset();
  const TopologyReport topo = AnalyzeTopology(mesh_);
  s_.ms_topology = w.ElapsedMs();
  s_.closed = topo.closed && !mesh_.faces.empty();
  s_.manifold = topo.manifold && !mesh_.faces.empty();
  s_.components = topo.components;
  s_.output_vertices = mesh_.num_vertices();
  s_.output_triangles = mesh_.num_faces();
  if (!mesh_.faces.empty() && !(s_.closed && s_.manifold)) {
    s_.warnings.push_back("hull mesh is not closed and manifold: " + topo.ToString());
  }
  if (s_.empty_views) s_.warnings.push_back(std::to_string(s_.empty_views) + " view(s) with an empty silhouette");
  s_.ms_total = total.ElapsedMs();
  return {std::move(mesh_), std::move(s_)};
}

}  // namespace

Result<EpvhResult> ComputeEpvh(const std::vector<EpvhView>& views, const EpvhOptions& options) {
  HC_RETURN_IF_ERROR(options.Validate());
  for (size_t i = 0; i < views.size(); ++i) {
    Status s = views[i].camera.Validate();
    if (!s.ok()) return s.WithContext("view " + std::to_string(i));
  }
  EpvhResult r = Hull(views, options).Run();
  const EpvhSummary& s = r.summary;
  // Complement cones leave the hull unbounded where no view sees every object
  // whole, and put a camera centre inside it where that centre is free in
  // every other view (recon/epvh.h): EPVH then finds viewing edges that start
  // at a centre or run to infinity and walks without an end. Such a frame is
  // recomputed with bounded cones (the old semantics: border runs pushed out
  // over their span, behind a camera carved; an empty view then constrains
  // nothing, the conservative choice), and counted.
  const bool degenerate = s.centre_inside_rays > 0 || s.unbounded_rays > 0 || s.unbounded_walks > 0 ||
                          (!r.mesh.faces.empty() && !(s.closed && s.manifold));
  if (options.free_outside_image && s.complement_views > 0 && degenerate) {
    EpvhOptions bounded = options;
    bounded.free_outside_image = false;
    bounded.skip_empty_views = true;
    const std::string why = s.ToString();
    const double ms_first = s.ms_total;
    const size_t s_first_complement = s.complement_views;
    r = Hull(views, bounded).Run();
    r.summary.bounded_fallback = true;
    r.summary.complement_views = s_first_complement;
    r.summary.ms_total += ms_first;
    r.summary.warnings.push_back("complement cones degenerate (" + why + "): recomputed with bounded cones");
  }
  Log("recon")->debug("epvh: {}", r.summary.ToString());
  return r;
}

}  // namespace hullcast::recon
