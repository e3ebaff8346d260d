// Binary masks in the two compact forms the silhouette pipeline works on: one bit
// per pixel (morphology is a handful of word operations per 64 pixels) and
// run-length rows (connected components and contours cost O(runs), not O(pixels)).
// A 1920×1080 mask is 32 K words or a few thousand runs, which is what keeps
// cleanup and contours far below the background subtraction itself (issue 5).
#pragma once

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

namespace hullcast::capture {

// Bit (x % 64) of word x / 64 of a row is pixel x; padding bits past the width are 0.
struct BitMask {
  int width = 0;
  int height = 0;
  int words_per_row = 0;
  std::vector<uint64_t> words;

  // Sets the size; reuses the allocation when it is large enough. Contents zero.
  void Reset(int w, int h);
  uint64_t* row(int y) { return words.data() + static_cast<size_t>(y) * words_per_row; }
  const uint64_t* row(int y) const { return words.data() + static_cast<size_t>(y) * words_per_row; }
  bool Get(int x, int y) const { return (row(y)[x >> 6] >> (x & 63)) & 1u; }
  void Set(int x, int y) { row(y)[x >> 6] |= uint64_t{1} << (x & 63); }
  // Mask of the valid bits of the last word of a row.
  uint64_t LastWordMask() const;
  int64_t CountOnes() const;
};

// Pixels [x0, x1) of one row.
struct Run {
  int32_t x0;
  int32_t x1;
};

// Runs of one value, row by row: the runs of row y are runs[row_begin[y] .. row_begin[y+1]),
// sorted by x and separated by at least one pixel.
struct RunMask {
  int width = 0;
  int height = 0;
  std::vector<Run> runs;
  std::vector<int32_t> row_begin;  // height + 1 entries

  void Clear(int w, int h);
  int32_t RowBegin(int y) const { return row_begin[y]; }
  int32_t RowEnd(int y) const { return row_begin[y + 1]; }
  int64_t Area() const;
  // Index of the run of row y that contains pixel x, or -1.
  int32_t Find(int x, int y) const;
};

enum class Connectivity { kFour, kEight };

// Connected components of a RunMask. Labels are 0..count-1 in the scan order of
// each component's first run (top-most row, then left-most).
struct RunLabels {
  int count = 0;
  std::vector<int32_t> label;       // per run
  std::vector<int64_t> area;        // per label, pixels
  std::vector<int32_t> first_run;   // per label: its first run in scan order
  std::vector<uint8_t> touches_border;  // per label: a pixel on the image border
};

// `parent` is scratch (reused between calls to avoid allocations).
void LabelRuns(const RunMask& runs, Connectivity connectivity, RunLabels* out, std::vector<int32_t>* parent);

// Conversions. BitsToRuns and the others reuse the output's allocations.
void BitsToRuns(const BitMask& bits, RunMask* out);
void RunsToBits(const RunMask& runs, BitMask* out);
// CV_8UC1, 255 on runs, 0 elsewhere; (re)allocates `mask` only when its size or type differ.
void RunsToMat(const RunMask& runs, cv::Mat* mask);
// Nonzero pixels of a CV_8UC1 image.
void MatToBits(const cv::Mat& mask, BitMask* out);
// The runs of the other value (background runs of a foreground RunMask).
void ComplementRuns(const RunMask& runs, RunMask* out);
// Union of two RunMasks of the same size whose runs do not overlap; touching runs merge.
void MergeRuns(const RunMask& a, const RunMask& b, RunMask* out);

// Morphology with a (2r+1)×(2r+1) square, as r passes of the 3×3 square (the
// 3×3 square is separable into a horizontal and a vertical pass of bit shifts).
// Erosion treats pixels outside the image as foreground and dilation as
// background, so the image border neither eats objects that touch it nor grows
// them. `scratch` is reused.
void Erode(BitMask* mask, int radius, BitMask* scratch);
void Dilate(BitMask* mask, int radius, BitMask* scratch);
void Open(BitMask* mask, int radius, BitMask* scratch);
void Close(BitMask* mask, int radius, BitMask* scratch);

}  // namespace hullcast::capture
