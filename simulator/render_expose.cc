#include "simulator/render_expose.h"

#include <algorithm>

namespace hullcast::sim {

void ExposeRowPortable(const ExposeRowArgs& row) {
  uint8_t* px = row.rgb;
  for (int i = 0; i < row.n; ++i, px += 3) {
    const int x = row.x0 + i;
    const uint8_t m = row.material[i];
    const float a[3] = {m == kExplicitAlbedo ? row.r[i] : row.stage_albedo[3 * m],
                        m == kExplicitAlbedo ? row.g[i] : row.stage_albedo[3 * m + 1],
                        m == kExplicitAlbedo ? row.b[i] : row.stage_albedo[3 * m + 2]};
    const float scale = row.light[i] * row.exposure;
    const uint64_t h = SplitMix64(row.cam_key ^ (static_cast<uint64_t>(row.y) * 65536u + static_cast<uint64_t>(x)));
    for (int c = 0; c < 3; ++c) {
      const float val = a[c] * scale + row.sigma * row.gauss[(h >> (16 * c)) & 0xFFFF];
      px[c] = static_cast<uint8_t>(std::clamp(val + 0.5f, 0.0f, 255.0f));
    }
  }
}

bool ExposeRowHasAvx512() {
#if defined(__x86_64__) && defined(__GNUC__)
  static const bool has = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") &&
                          __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512vl") &&
                          __builtin_cpu_supports("avx512vbmi");
  return has;
#else
  return false;
#endif
}

void ExposeRow(const ExposeRowArgs& row) {
#if defined(__x86_64__) && defined(__GNUC__)
  if (ExposeRowHasAvx512()) {
    ExposeRowAvx512(row);
    return;
  }
#endif
  ExposeRowPortable(row);
}

#if !(defined(__x86_64__) && defined(__GNUC__))
void ExposeRowAvx512(const ExposeRowArgs& row) { ExposeRowPortable(row); }
#endif

}  // namespace hullcast::sim
