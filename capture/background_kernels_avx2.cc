// AVX2+FMA build of the background kernels (compiled with -mavx2 -mfma, see
// capture/CMakeLists.txt; called only when __builtin_cpu_supports says so).
// Eight pixels per step: the interleaved RGB bytes are split into planes with two
// byte shuffles per channel, widened to float, and tested with the division-free
// forms of background_kernels.h; the comparison masks become 8 bits each.
#include <immintrin.h>

#include "capture/background_kernels.h"

namespace hullcast::capture::internal {

namespace {

// Splits 8 interleaved RGB pixels (24 bytes, no over-read) into 8 floats per channel.
inline void Load8(const uint8_t* p, __m256* r, __m256* g, __m256* b) {
  const __m128i lo = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p));       // bytes 0..15
  const __m128i hi = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(p + 16));  // bytes 16..23
  const __m128i r_lo = _mm_setr_epi8(0, 3, 6, 9, 12, 15, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1);
  const __m128i r_hi = _mm_setr_epi8(-1, -1, -1, -1, -1, -1, 2, 5, -1, -1, -1, -1, -1, -1, -1, -1);
  const __m128i g_lo = _mm_setr_epi8(1, 4, 7, 10, 13, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1);
  const __m128i g_hi = _mm_setr_epi8(-1, -1, -1, -1, -1, 0, 3, 6, -1, -1, -1, -1, -1, -1, -1, -1);
  const __m128i b_lo = _mm_setr_epi8(2, 5, 8, 11, 14, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1);
  const __m128i b_hi = _mm_setr_epi8(-1, -1, -1, -1, -1, 1, 4, 7, -1, -1, -1, -1, -1, -1, -1, -1);
  const __m128i r8 = _mm_or_si128(_mm_shuffle_epi8(lo, r_lo), _mm_shuffle_epi8(hi, r_hi));
  const __m128i g8 = _mm_or_si128(_mm_shuffle_epi8(lo, g_lo), _mm_shuffle_epi8(hi, g_hi));
  const __m128i b8 = _mm_or_si128(_mm_shuffle_epi8(lo, b_lo), _mm_shuffle_epi8(hi, b_hi));
  *r = _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(r8));
  *g = _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(g8));
  *b = _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(b8));
}

inline __m256 LoadPlane8(const uint8_t* p) {
  return _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(p))));
}

}  // namespace

void StatRowAvx2(const StatRow& row) {
  const __m256 min_alpha = _mm256_set1_ps(row.min_alpha);
  const __m256 max_alpha = _mm256_set1_ps(row.max_alpha);
  uint8_t* out = reinterpret_cast<uint8_t*>(row.bits);
  const int full = row.width & ~7;
  for (int x = 0; x < full; x += 8) {
    __m256 r, g, b;
    Load8(row.rgb + 3 * x, &r, &g, &b);
    const __m256 er = LoadPlane8(row.er + x);
    const __m256 eg = LoadPlane8(row.eg + x);
    const __m256 eb = LoadPlane8(row.eb + x);
    const __m256 thr = _mm256_loadu_ps(row.thr + x);
    const __m256 p = _mm256_fmadd_ps(b, eb, _mm256_fmadd_ps(g, eg, _mm256_mul_ps(r, er)));
    const __m256 q = _mm256_fmadd_ps(b, b, _mm256_fmadd_ps(g, g, _mm256_mul_ps(r, r)));
    const __m256 ee = _mm256_fmadd_ps(eb, eb, _mm256_fmadd_ps(eg, eg, _mm256_mul_ps(er, er)));
    const __m256 cross2 = _mm256_fnmadd_ps(p, p, _mm256_mul_ps(q, ee));  // |I × E|²
    const __m256 chroma = _mm256_cmp_ps(cross2, _mm256_mul_ps(thr, ee), _CMP_GT_OQ);
    const __m256 dark = _mm256_cmp_ps(p, _mm256_mul_ps(min_alpha, ee), _CMP_LT_OQ);
    const __m256 bright = _mm256_cmp_ps(p, _mm256_mul_ps(max_alpha, ee), _CMP_GT_OQ);
    const __m256 fg = _mm256_or_ps(chroma, _mm256_or_ps(dark, bright));
    out[x >> 3] = static_cast<uint8_t>(_mm256_movemask_ps(fg));
  }
  if (full < row.width) {
    uint64_t word = full & 63 ? row.bits[full >> 6] & ((uint64_t{1} << (full & 63)) - 1) : 0;
    for (int x = full; x < row.width; ++x) {
      const uint8_t* p = row.rgb + 3 * x;
      const bool fg = StatForeground(p[0], p[1], p[2], row.er[x], row.eg[x], row.eb[x], row.thr[x], row.min_alpha,
                                     row.max_alpha);
      word |= static_cast<uint64_t>(fg) << (x & 63);
    }
    row.bits[full >> 6] = word;
  }
}

void KeyRowAvx2(const KeyRow& row) {
  const __m256 a0 = _mm256_set1_ps(row.axis[0]), a1 = _mm256_set1_ps(row.axis[1]), a2 = _mm256_set1_ps(row.axis[2]);
  const __m256 p0 = _mm256_set1_ps(row.perp[0]), p1 = _mm256_set1_ps(row.perp[1]), p2 = _mm256_set1_ps(row.perp[2]);
  const __m256 y0 = _mm256_set1_ps(row.grey[0]), y1 = _mm256_set1_ps(row.grey[1]), y2 = _mm256_set1_ps(row.grey[2]);
  const __m256 tan = _mm256_set1_ps(row.tan), sat = _mm256_set1_ps(row.sat);
  const __m256 min_chroma = _mm256_set1_ps(row.min_chroma);
  const __m256 abs_mask = _mm256_castsi256_ps(_mm256_set1_epi32(0x7fffffff));
  uint8_t* out = reinterpret_cast<uint8_t*>(row.bits);
  const int full = row.width & ~7;
  for (int x = 0; x < full; x += 8) {
    __m256 r, g, b;
    Load8(row.rgb + 3 * x, &r, &g, &b);
    const __m256 beta = _mm256_fmadd_ps(b, a2, _mm256_fmadd_ps(g, a1, _mm256_mul_ps(r, a0)));
    const __m256 gamma = _mm256_fmadd_ps(b, p2, _mm256_fmadd_ps(g, p1, _mm256_mul_ps(r, p0)));
    const __m256 y = _mm256_fmadd_ps(b, y2, _mm256_fmadd_ps(g, y1, _mm256_mul_ps(r, y0)));
    const __m256 strong = _mm256_cmp_ps(beta, min_chroma, _CMP_GE_OQ);
    const __m256 hue = _mm256_cmp_ps(_mm256_and_ps(gamma, abs_mask), _mm256_mul_ps(tan, beta), _CMP_LE_OQ);
    const __m256 saturated = _mm256_cmp_ps(beta, _mm256_mul_ps(sat, y), _CMP_GE_OQ);
    const __m256 key = _mm256_and_ps(strong, _mm256_and_ps(hue, saturated));
    out[x >> 3] = static_cast<uint8_t>(~_mm256_movemask_ps(key));
  }
  if (full < row.width) {
    uint64_t word = full & 63 ? row.bits[full >> 6] & ((uint64_t{1} << (full & 63)) - 1) : 0;
    for (int x = full; x < row.width; ++x) {
      const uint8_t* p = row.rgb + 3 * x;
      word |= static_cast<uint64_t>(!KeyBackground(p[0], p[1], p[2], row)) << (x & 63);
    }
    row.bits[full >> 6] = word;
  }
}

}  // namespace hullcast::capture::internal
