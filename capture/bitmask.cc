#include "capture/bitmask.h"

#include <algorithm>
#include <bit>
#include <cstring>

namespace hullcast::capture {

void BitMask::Reset(int w, int h) {
  width = w;
  height = h;
  words_per_row = (w + 63) / 64;
  words.assign(static_cast<size_t>(words_per_row) * h, 0);
}

uint64_t BitMask::LastWordMask() const {
  const int rem = width & 63;
  return rem == 0 ? ~uint64_t{0} : (uint64_t{1} << rem) - 1;
}

int64_t BitMask::CountOnes() const {
  int64_t n = 0;
  for (uint64_t w : words) n += std::popcount(w);
  return n;
}

void RunMask::Clear(int w, int h) {
  width = w;
  height = h;
  runs.clear();
  row_begin.assign(static_cast<size_t>(h) + 1, 0);
}

int64_t RunMask::Area() const {
  int64_t a = 0;
  for (const Run& r : runs) a += r.x1 - r.x0;
  return a;
}

int32_t RunMask::Find(int x, int y) const {
  if (y < 0 || y >= height) return -1;
  const Run* b = runs.data() + row_begin[y];
  const Run* e = runs.data() + row_begin[y + 1];
  // First run with x1 > x.
  const Run* it = std::upper_bound(b, e, x, [](int v, const Run& r) { return v < r.x1; });
  if (it != e && it->x0 <= x) return static_cast<int32_t>(it - runs.data());
  return -1;
}

namespace {

int32_t FindRoot(std::vector<int32_t>& parent, int32_t i) {
  while (parent[i] != i) {
    parent[i] = parent[parent[i]];  // path halving
    i = parent[i];
  }
  return i;
}

void Unite(std::vector<int32_t>& parent, int32_t a, int32_t b) {
  a = FindRoot(parent, a);
  b = FindRoot(parent, b);
  if (a == b) return;
  // The smaller index becomes the root so a root is its component's first run.
  if (a < b) parent[b] = a; else parent[a] = b;
}

}  // namespace

void LabelRuns(const RunMask& rm, Connectivity connectivity, RunLabels* out, std::vector<int32_t>* parent_buf) {
  const int32_t n = static_cast<int32_t>(rm.runs.size());
  std::vector<int32_t>& parent = *parent_buf;
  parent.resize(n);
  for (int32_t i = 0; i < n; ++i) parent[i] = i;
  // Runs a (row y) and b (row y-1) touch when their x ranges, widened by one pixel
  // for 8-connectivity, overlap.
  const int slack = connectivity == Connectivity::kEight ? 1 : 0;
  for (int y = 1; y < rm.height; ++y) {
    int32_t i = rm.RowBegin(y), ie = rm.RowEnd(y);
    int32_t j = rm.RowBegin(y - 1), je = rm.RowEnd(y - 1);
    while (i < ie && j < je) {
      const Run& a = rm.runs[i];
      const Run& b = rm.runs[j];
      if (b.x0 < a.x1 + slack && a.x0 < b.x1 + slack) Unite(parent, i, j);
      // Advance the run that ends first; the other may still touch the next one.
      if (a.x1 < b.x1) ++i; else ++j;
    }
  }
  out->label.resize(n);
  out->area.clear();
  out->first_run.clear();
  out->touches_border.clear();
  int count = 0;
  // Roots are the smallest index of their component, so one forward pass assigns
  // labels in scan order and every non-root finds its root already labelled.
  for (int32_t i = 0; i < n; ++i) {
    const int32_t r = FindRoot(parent, i);
    if (r == i) {
      out->label[i] = count++;
      out->area.push_back(0);
      out->first_run.push_back(i);
      out->touches_border.push_back(0);
    } else {
      out->label[i] = out->label[r];
    }
  }
  out->count = count;
  for (int y = 0; y < rm.height; ++y) {
    const bool edge_row = y == 0 || y == rm.height - 1;
    for (int32_t i = rm.RowBegin(y); i < rm.RowEnd(y); ++i) {
      const Run& r = rm.runs[i];
      const int32_t l = out->label[i];
      out->area[l] += r.x1 - r.x0;
      if (edge_row || r.x0 == 0 || r.x1 == rm.width) out->touches_border[l] = 1;
    }
  }
}

void BitsToRuns(const BitMask& bits, RunMask* out) {
  out->Clear(bits.width, bits.height);
  const int nw = bits.words_per_row;
  for (int y = 0; y < bits.height; ++y) {
    const uint64_t* row = bits.row(y);
    bool in = false;
    int start = 0;
    for (int w = 0; w < nw; ++w) {
      const uint64_t v = row[w];
      if (!in && v == 0) continue;
      if (in && v == ~uint64_t{0}) continue;
      // Bit i of t is set where pixel i differs from pixel i-1.
      uint64_t t = v ^ ((v << 1) | (in ? 1u : 0u));
      while (t != 0) {
        const int x = w * 64 + std::countr_zero(t);
        t &= t - 1;
        if (!in) {
          start = x;
        } else {
          out->runs.push_back({start, x});
        }
        in = !in;
      }
    }
    if (in) out->runs.push_back({start, bits.width});
    out->row_begin[y + 1] = static_cast<int32_t>(out->runs.size());
  }
}

namespace {
void SetBitRange(uint64_t* row, int x0, int x1) {
  if (x0 >= x1) return;
  int w0 = x0 >> 6, w1 = (x1 - 1) >> 6;
  const uint64_t first = ~uint64_t{0} << (x0 & 63);
  const uint64_t last = ~uint64_t{0} >> (63 - ((x1 - 1) & 63));
  if (w0 == w1) {
    row[w0] |= first & last;
    return;
  }
  row[w0] |= first;
  for (int w = w0 + 1; w < w1; ++w) row[w] = ~uint64_t{0};
  row[w1] |= last;
}
}  // namespace

void RunsToBits(const RunMask& runs, BitMask* out) {
  out->Reset(runs.width, runs.height);
  for (int y = 0; y < runs.height; ++y) {
    uint64_t* row = out->row(y);
    for (int32_t i = runs.RowBegin(y); i < runs.RowEnd(y); ++i) SetBitRange(row, runs.runs[i].x0, runs.runs[i].x1);
  }
}

void RunsToMat(const RunMask& runs, cv::Mat* mask) {
  if (mask->rows != runs.height || mask->cols != runs.width || mask->type() != CV_8UC1) {
    mask->create(runs.height, runs.width, CV_8UC1);
  }
  for (int y = 0; y < runs.height; ++y) {
    uint8_t* row = mask->ptr<uint8_t>(y);
    int x = 0;
    for (int32_t i = runs.RowBegin(y); i < runs.RowEnd(y); ++i) {
      const Run& r = runs.runs[i];
      std::memset(row + x, 0, r.x0 - x);
      std::memset(row + r.x0, 255, r.x1 - r.x0);
      x = r.x1;
    }
    std::memset(row + x, 0, runs.width - x);
  }
}

void MatToBits(const cv::Mat& mask, BitMask* out) {
  out->Reset(mask.cols, mask.rows);
  for (int y = 0; y < mask.rows; ++y) {
    const uint8_t* src = mask.ptr<uint8_t>(y);
    uint64_t* row = out->row(y);
    for (int x = 0; x < mask.cols; ++x) {
      row[x >> 6] |= static_cast<uint64_t>(src[x] != 0) << (x & 63);
    }
  }
}

void ComplementRuns(const RunMask& in, RunMask* out) {
  out->Clear(in.width, in.height);
  for (int y = 0; y < in.height; ++y) {
    int x = 0;
    for (int32_t i = in.RowBegin(y); i < in.RowEnd(y); ++i) {
      const Run& r = in.runs[i];
      if (r.x0 > x) out->runs.push_back({x, r.x0});
      x = r.x1;
    }
    if (x < in.width) out->runs.push_back({x, in.width});
    out->row_begin[y + 1] = static_cast<int32_t>(out->runs.size());
  }
}

void MergeRuns(const RunMask& a, const RunMask& b, RunMask* out) {
  out->Clear(a.width, a.height);
  for (int y = 0; y < a.height; ++y) {
    int32_t i = a.RowBegin(y), ie = a.RowEnd(y);
    int32_t j = b.RowBegin(y), je = b.RowEnd(y);
    const size_t row_start = out->runs.size();
    while (i < ie || j < je) {
      Run r;
      if (j >= je || (i < ie && a.runs[i].x0 < b.runs[j].x0)) r = a.runs[i++]; else r = b.runs[j++];
      if (out->runs.size() > row_start && out->runs.back().x1 >= r.x0) {
        out->runs.back().x1 = std::max(out->runs.back().x1, r.x1);
      } else {
        out->runs.push_back(r);
      }
    }
    out->row_begin[y + 1] = static_cast<int32_t>(out->runs.size());
  }
}

namespace {

// One 3×3 pass: horizontal min/max of each pixel and its two neighbours, then
// vertical over three rows. `outside` is the value of pixels beyond the image.
template <bool kErode>
void Pass3x3(BitMask* m, BitMask* scratch) {
  const int nw = m->words_per_row;
  const int h = m->height;
  const uint64_t pad = m->LastWordMask();
  const uint64_t outside = kErode ? ~uint64_t{0} : 0;
  scratch->width = m->width;
  scratch->height = h;
  scratch->words_per_row = nw;
  scratch->words.resize(m->words.size());
  for (int y = 0; y < h; ++y) {
    const uint64_t* src = m->row(y);
    uint64_t* dst = scratch->row(y);
    for (int w = 0; w < nw; ++w) {
      uint64_t v = src[w];
      uint64_t prev = w > 0 ? src[w - 1] : outside;
      uint64_t next = w + 1 < nw ? src[w + 1] : outside;
      if (w == nw - 1) v |= outside & ~pad;  // padding bits count as outside
      if (w + 2 == nw) next |= outside & ~pad;
      const uint64_t left = (v << 1) | (prev >> 63);   // pixel x-1 at bit x
      const uint64_t right = (v >> 1) | (next << 63);  // pixel x+1 at bit x
      dst[w] = kErode ? (v & left & right) : (v | left | right);
    }
  }
  for (int y = 0; y < h; ++y) {
    const uint64_t* up = y > 0 ? scratch->row(y - 1) : nullptr;
    const uint64_t* mid = scratch->row(y);
    const uint64_t* down = y + 1 < h ? scratch->row(y + 1) : nullptr;
    uint64_t* dst = m->row(y);
    for (int w = 0; w < nw; ++w) {
      const uint64_t u = up ? up[w] : outside;
      const uint64_t d = down ? down[w] : outside;
      dst[w] = kErode ? (u & mid[w] & d) : (u | mid[w] | d);
    }
    dst[nw - 1] &= pad;
  }
}

}  // namespace

void Erode(BitMask* m, int radius, BitMask* scratch) {
  for (int i = 0; i < radius; ++i) Pass3x3<true>(m, scratch);
}
void Dilate(BitMask* m, int radius, BitMask* scratch) {
  for (int i = 0; i < radius; ++i) Pass3x3<false>(m, scratch);
}
void Open(BitMask* m, int radius, BitMask* scratch) {
  Erode(m, radius, scratch);
  Dilate(m, radius, scratch);
}
void Close(BitMask* m, int radius, BitMask* scratch) {
  Dilate(m, radius, scratch);
  Erode(m, radius, scratch);
}

}  // namespace hullcast::capture
