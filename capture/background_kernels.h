// Internal: the per-row kernels of BackgroundModel::Subtract, in a baseline build
// (background_kernels.cc, x86-64-v2) and an AVX2+FMA build
// (background_kernels_avx2.cc). Both write one bit per pixel into a zeroed row of
// a BitMask. Not part of the library's interface.
#pragma once

#include <cstdint>

namespace hullcast::capture::internal {

// Statistical test of background_model.h, with P = I·E, Q = |I|², EE = |E|²:
//   foreground ⇔ Q·EE − P² > thr·EE   (CD² > thr, CD = |I × E| / |E|)
//             ∨ P < min_alpha·EE  ∨  P > max_alpha·EE
struct StatRow {
  const uint8_t* rgb;  // interleaved RGB8
  const uint8_t* er;   // mean, one plane per channel, ≥ 1 per channel
  const uint8_t* eg;
  const uint8_t* eb;
  const float* thr;    // (chroma_threshold · b)²
  int width;
  float min_alpha, max_alpha;
  uint64_t* bits;
};

// Chroma-key test: β = I·axis, γ = I·perp, Y = I·grey;
//   background ⇔ β ≥ min_chroma ∧ |γ| ≤ tan·β ∧ β ≥ sat·Y
struct KeyRow {
  const uint8_t* rgb;
  int width;
  float axis[3], perp[3], grey[3];
  float tan, sat, min_chroma;
  uint64_t* bits;
};

void StatRowScalar(const StatRow& row);
void KeyRowScalar(const KeyRow& row);
#if defined(__x86_64__)
void StatRowAvx2(const StatRow& row);
void KeyRowAvx2(const KeyRow& row);
#endif

// Scalar tests of one pixel, shared by the tails of the AVX2 kernels.
inline bool StatForeground(int r, int g, int b, int er, int eg, int eb, float thr, float min_alpha,
                           float max_alpha) {
  const float fr = static_cast<float>(r), fg = static_cast<float>(g), fb = static_cast<float>(b);
  const float ar = static_cast<float>(er), ag = static_cast<float>(eg), ab = static_cast<float>(eb);
  const float p = fr * ar + fg * ag + fb * ab;
  const float q = fr * fr + fg * fg + fb * fb;
  const float ee = ar * ar + ag * ag + ab * ab;
  return q * ee - p * p > thr * ee || p < min_alpha * ee || p > max_alpha * ee;
}

inline bool KeyBackground(int r, int g, int b, const KeyRow& k) {
  const float fr = static_cast<float>(r), fg = static_cast<float>(g), fb = static_cast<float>(b);
  const float beta = fr * k.axis[0] + fg * k.axis[1] + fb * k.axis[2];
  const float gamma = fr * k.perp[0] + fg * k.perp[1] + fb * k.perp[2];
  const float y = fr * k.grey[0] + fg * k.grey[1] + fb * k.grey[2];
  return beta >= k.min_chroma && (gamma < 0 ? -gamma : gamma) <= k.tan * beta && beta >= k.sat * y;
}

}  // namespace hullcast::capture::internal
