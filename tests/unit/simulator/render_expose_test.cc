// The renderer's exposure + noise pass (simulator/render_expose.h): the
// AVX-512 build gives the bytes of the portable one (random rows: lengths that
// are and are not multiples of 16, odd offsets, every material, light and
// albedo values that clip at 0 and 255, large noise), and the portable one is
// the documented formula.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "simulator/render_expose.h"

namespace hullcast::sim {
namespace {

struct Row {
  std::vector<float> light, r, g, b, gauss;
  std::vector<uint8_t> material;
  float stage_albedo[3 * kExplicitAlbedo];
  ExposeRowArgs args;
};

Row RandomRow(std::mt19937_64& rng, int n) {
  Row row;
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  row.light.resize(n);
  row.r.resize(n);
  row.g.resize(n);
  row.b.resize(n);
  row.material.resize(n);
  for (int i = 0; i < n; ++i) {
    row.light[i] = 1.4f * unit(rng);
    row.r[i] = unit(rng);
    row.g[i] = unit(rng);
    row.b[i] = unit(rng);
    row.material[i] = static_cast<uint8_t>(rng() % (kExplicitAlbedo + 1));
  }
  for (float& a : row.stage_albedo) a = unit(rng);
  row.gauss.resize(65536);
  for (float& x : row.gauss) x = normal(rng);
  row.args.x0 = static_cast<int>(rng() % 1900);
  row.args.n = n;
  row.args.y = static_cast<int>(rng() % 1080);
  row.args.light = row.light.data();
  row.args.material = row.material.data();
  row.args.r = row.r.data();
  row.args.g = row.g.data();
  row.args.b = row.b.data();
  row.args.stage_albedo = row.stage_albedo;
  row.args.cam_key = rng();
  row.args.exposure = 50.0f + 300.0f * unit(rng);  // bright rows clip at 255
  row.args.sigma = 40.0f * unit(rng);               // and dark noisy ones at 0
  row.args.gauss = row.gauss.data();
  return row;
}

TEST(ExposeRowTest, PortableIsTheFormula) {
  std::mt19937_64 rng(11);
  Row row = RandomRow(rng, 37);
  std::vector<uint8_t> rgb(3 * 37);
  row.args.rgb = rgb.data();
  ExposeRowPortable(row.args);
  int clipped = 0;
  for (int i = 0; i < 37; ++i) {
    const uint8_t m = row.material[i];
    const uint64_t h = SplitMix64(row.args.cam_key ^ (static_cast<uint64_t>(row.args.y) * 65536u + row.args.x0 + i));
    for (int c = 0; c < 3; ++c) {
      const float a = m == kExplicitAlbedo ? (c == 0 ? row.r[i] : c == 1 ? row.g[i] : row.b[i]) : row.stage_albedo[3 * m + c];
      const double val = double(a) * row.light[i] * row.args.exposure + row.args.sigma * row.gauss[(h >> (16 * c)) & 0xFFFF];
      const double expected = std::clamp(std::floor(val + 0.5), 0.0, 255.0);
      clipped += expected == 0 || expected == 255;
      EXPECT_NEAR(rgb[3 * i + c], expected, 1.0) << "pixel " << i << " channel " << c;
    }
  }
  EXPECT_GT(clipped, 0);  // the clamp is exercised
}

TEST(ExposeRowTest, Avx512BuildGivesThePortableBytes) {
  if (!ExposeRowHasAvx512()) GTEST_SKIP() << "no AVX-512 on this CPU: ExposeRow runs the portable build";
  std::mt19937_64 rng(5);
  int rows = 0;
  for (int n : {1, 15, 16, 17, 31, 32, 160, 320, 333, 640}) {
    for (int rep = 0; rep < 20; ++rep, ++rows) {
      Row row = RandomRow(rng, n);
      std::vector<uint8_t> portable(3 * n + 16, 0xAB), fast(3 * n + 16, 0xAB);
      row.args.rgb = portable.data();
      ExposeRowPortable(row.args);
      row.args.rgb = fast.data();
      ExposeRowAvx512(row.args);
      ASSERT_EQ(portable, fast) << "n " << n << " rep " << rep;  // also: nothing written past 3 n bytes
    }
  }
  EXPECT_EQ(rows, 200);
}

}  // namespace
}  // namespace hullcast::sim
