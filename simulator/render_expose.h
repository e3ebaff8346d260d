// The last per-pixel step of the studio renderer (simulator/render.cc): light
// and albedo → 8-bit RGB with the sensor's exposure and noise, for one run of
// pixels of one row. It is most of a view's work once the rays are culled
// (every pixel pays a 64-bit hash and three noise lookups, where only a few
// thousand cast rays), so it has an AVX-512 build (render_expose_avx512.cc,
// 16 pixels per step) beside the portable one; both compute exactly the same
// bytes: the same float operations in the same order, no fused multiply-add
// (that file is compiled with -ffp-contract=off), truncation as the scalar
// cast does. ExposeRow picks the build at run time.
#pragma once

#include <cstdint>

namespace hullcast::sim {

// material[i] < kExplicitAlbedo: the stage albedo stage_albedo[material[i]]
// (floor, backdrop, dark studio); kExplicitAlbedo: albedo (r[i], g[i], b[i])
// (an actor's interpolated vertex colour).
inline constexpr uint8_t kExplicitAlbedo = 3;

struct ExposeRowArgs {
  int x0 = 0, n = 0;  // pixels x0 .. x0 + n - 1 of row y
  int y = 0;
  const float* light = nullptr;     // n: ambient + key light factor of each pixel
  const uint8_t* material = nullptr;  // n
  const float* r = nullptr;         // n each: explicit albedo (read where material == kExplicitAlbedo)
  const float* g = nullptr;
  const float* b = nullptr;
  const float* stage_albedo = nullptr;  // 3 per stage material (kExplicitAlbedo of them), RGB
  uint64_t cam_key = 0;             // noise key of (seed, frame, camera)
  float exposure = 0;               // grey levels per unit light
  float sigma = 0;                  // noise standard deviation, grey levels
  const float* gauss = nullptr;     // 65536 standard normal samples
  uint8_t* rgb = nullptr;           // 3 n bytes: pixel x0 of row y
};

// Per pixel: scale = light · exposure; h = SplitMix64(cam_key ^ (y · 65536 + x));
// channel c = clamp(albedo_c · scale + sigma · gauss[(h >> 16c) & 0xFFFF] + 0.5, 0, 255),
// truncated.
void ExposeRow(const ExposeRowArgs& row);
void ExposeRowPortable(const ExposeRowArgs& row);
// Runs the AVX-512 build; only where ExposeRowHasAvx512() (tests compare both).
void ExposeRowAvx512(const ExposeRowArgs& row);
bool ExposeRowHasAvx512();

inline uint64_t SplitMix64(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

}  // namespace hullcast::sim
