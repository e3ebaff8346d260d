// Baseline (x86-64-v2) build of the background kernels: plain loops over 64-pixel
// words, used on CPUs without AVX2 and as the reference the AVX2 build is tested
// against.
#include "capture/background_kernels.h"

namespace hullcast::capture::internal {

void StatRowScalar(const StatRow& row) {
  for (int x0 = 0; x0 < row.width; x0 += 64) {
    const int n = row.width - x0 < 64 ? row.width - x0 : 64;
    uint64_t word = 0;
    for (int i = 0; i < n; ++i) {
      const int x = x0 + i;
      const uint8_t* p = row.rgb + 3 * x;
      const bool fg = StatForeground(p[0], p[1], p[2], row.er[x], row.eg[x], row.eb[x], row.thr[x], row.min_alpha,
                                     row.max_alpha);
      word |= static_cast<uint64_t>(fg) << i;
    }
    row.bits[x0 >> 6] = word;
  }
}

void KeyRowScalar(const KeyRow& row) {
  for (int x0 = 0; x0 < row.width; x0 += 64) {
    const int n = row.width - x0 < 64 ? row.width - x0 : 64;
    uint64_t word = 0;
    for (int i = 0; i < n; ++i) {
      const uint8_t* p = row.rgb + 3 * (x0 + i);
      word |= static_cast<uint64_t>(!KeyBackground(p[0], p[1], p[2], row)) << i;
    }
    row.bits[x0 >> 6] = word;
  }
}

}  // namespace hullcast::capture::internal
