// AVX-512 build of ExposeRow (render_expose.h): 16 pixels per step. Compiled
// with -mavx512f -mavx512dq -mavx512bw -mavx512vbmi -ffp-contract=off
// (simulator/CMakeLists.txt); called only where the CPU has them. Bit-exact
// with ExposeRowPortable: the hash is the same 64-bit SplitMix (vpmullq), the
// noise samples are gathered from the same table, every float operation is
// the scalar one (a separate multiply and add, never fused), the clamp is
// max/min (the same as std::clamp for the finite values here) and the cast
// truncates (vcvttps2dq, then the low byte, as static_cast<uint8_t> of the
// clamped float does). A row's last n % 16 pixels take the portable code.
#include "simulator/render_expose.h"

#if defined(__x86_64__) && defined(__GNUC__)
// GCC 12's AVX-512 headers build vectors from _mm512_undefined_*(), which
// -Wmaybe-uninitialized reports at every use (a known false positive).
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <immintrin.h>

namespace hullcast::sim {
namespace {

inline __m512i SplitMix8(__m512i x) {
  x = _mm512_add_epi64(x, _mm512_set1_epi64(static_cast<long long>(0x9E3779B97F4A7C15ull)));
  x = _mm512_mullo_epi64(_mm512_xor_si512(x, _mm512_srli_epi64(x, 30)),
                         _mm512_set1_epi64(static_cast<long long>(0xBF58476D1CE4E5B9ull)));
  x = _mm512_mullo_epi64(_mm512_xor_si512(x, _mm512_srli_epi64(x, 27)),
                         _mm512_set1_epi64(static_cast<long long>(0x94D049BB133111EBull)));
  return _mm512_xor_si512(x, _mm512_srli_epi64(x, 31));
}

// Low 32 bits of each 64-bit lane of (lo, hi) >> shift, as 16 32-bit lanes, & 0xFFFF.
inline __m512i NoiseIndex(__m512i lo, __m512i hi, int shift) {
  const __m256i a = _mm512_cvtepi64_epi32(_mm512_srli_epi64(lo, shift));
  const __m256i b = _mm512_cvtepi64_epi32(_mm512_srli_epi64(hi, shift));
  return _mm512_and_si512(_mm512_inserti64x4(_mm512_castsi256_si512(a), b, 1), _mm512_set1_epi32(0xFFFF));
}

}  // namespace

void ExposeRowAvx512(const ExposeRowArgs& row) {
  const int full = row.n / 16 * 16;
  __m512 table[3];
  for (int c = 0; c < 3; ++c) {
    alignas(64) float t[16] = {};
    for (int m = 0; m < kExplicitAlbedo; ++m) t[m] = row.stage_albedo[3 * m + c];
    table[c] = _mm512_load_ps(t);
  }
  const float* explicit_albedo[3] = {row.r, row.g, row.b};
  // Byte k of the 48 output bytes (pixel k / 3, channel k % 3) comes from byte
  // 16 (k % 3) + k / 3 of [R0..R15 | G0..G15 | B0..B15 | unused].
  alignas(64) uint8_t perm_bytes[64];
  for (int k = 0; k < 64; ++k) perm_bytes[k] = static_cast<uint8_t>(k < 48 ? 16 * (k % 3) + k / 3 : 63);
  const __m512i perm = _mm512_load_si512(perm_bytes);
  const __m512i lanes_lo = _mm512_set_epi64(7, 6, 5, 4, 3, 2, 1, 0);
  const __m512i lanes_hi = _mm512_set_epi64(15, 14, 13, 12, 11, 10, 9, 8);
  const __m512i key = _mm512_set1_epi64(static_cast<long long>(row.cam_key));
  const __m512 exposure = _mm512_set1_ps(row.exposure);
  const __m512 sigma = _mm512_set1_ps(row.sigma);
  const __m512 half = _mm512_set1_ps(0.5f), zero = _mm512_setzero_ps(), top = _mm512_set1_ps(255.0f);
  const __m512i explicit_id = _mm512_set1_epi32(kExplicitAlbedo);
  for (int i = 0; i < full; i += 16) {
    const uint64_t base = static_cast<uint64_t>(row.y) * 65536u + static_cast<uint64_t>(row.x0 + i);
    const __m512i b = _mm512_set1_epi64(static_cast<long long>(base));
    const __m512i h_lo = SplitMix8(_mm512_xor_si512(key, _mm512_add_epi64(b, lanes_lo)));
    const __m512i h_hi = SplitMix8(_mm512_xor_si512(key, _mm512_add_epi64(b, lanes_hi)));
    const __m512 scale = _mm512_mul_ps(_mm512_loadu_ps(row.light + i), exposure);
    const __m512i mat =
        _mm512_cvtepu8_epi32(_mm_loadu_si128(reinterpret_cast<const __m128i*>(row.material + i)));
    const __mmask16 is_explicit = _mm512_cmpeq_epi32_mask(mat, explicit_id);
    __m128i out[3];
    for (int c = 0; c < 3; ++c) {
      __m512 a = _mm512_permutexvar_ps(mat, table[c]);
      a = _mm512_mask_loadu_ps(a, is_explicit, explicit_albedo[c] + i);
      const __m512 g = _mm512_i32gather_ps(NoiseIndex(h_lo, h_hi, 16 * c), row.gauss, 4);
      __m512 v = _mm512_add_ps(_mm512_mul_ps(a, scale), _mm512_mul_ps(sigma, g));
      v = _mm512_min_ps(_mm512_max_ps(_mm512_add_ps(v, half), zero), top);
      out[c] = _mm512_cvtepi32_epi8(_mm512_cvttps_epi32(v));
    }
    __m512i planes = _mm512_castsi128_si512(out[0]);
    planes = _mm512_inserti32x4(planes, out[1], 1);
    planes = _mm512_inserti32x4(planes, out[2], 2);
    _mm512_mask_storeu_epi8(row.rgb + 3 * i, (__mmask64{1} << 48) - 1, _mm512_permutexvar_epi8(perm, planes));
  }
  if (full < row.n) {
    ExposeRowArgs tail = row;
    tail.x0 = row.x0 + full;
    tail.n = row.n - full;
    tail.light += full;
    tail.material += full;
    tail.r += full;
    tail.g += full;
    tail.b += full;
    tail.rgb += 3 * full;
    ExposeRowPortable(tail);
  }
}

}  // namespace hullcast::sim
#endif
