#include "env/render/smoothscale.h"

#include <gtest/gtest.h>

#include <map>
#include <vector>

namespace xgdrl::env {
namespace {

TEST(SmoothscaleTest, FlatColoursComeOutTwoLower) {
  // Measured with pygame (car_racing.md 6.5).
  const auto lut = SmoothscaleFlatLut(1000, 800, 96, 96);
  EXPECT_EQ(lut[204], 202);
  EXPECT_EQ(lut[102], 100);
  EXPECT_EQ(lut[230], 228);
  EXPECT_EQ(lut[104], 102);
  EXPECT_EQ(lut[107], 105);
  EXPECT_EQ(lut[0], 0);
}

TEST(SmoothscaleTest, LutMatchesTheFullFilterOnFlatImages) {
  const auto lut = SmoothscaleFlatLut(1000, 800, 96, 96);
  for (int v : {1, 51, 77, 102, 204, 255}) {
    std::vector<uint8_t> src(1000 * 800 * 3, static_cast<uint8_t>(v));
    std::vector<uint8_t> dst(96 * 96 * 3);
    SmoothscaleShrink(src.data(), 1000, 800, dst.data(), 96, 96);
    std::map<int, int> count;
    for (uint8_t x : dst) ++count[x];
    int mode = -1, best = 0;
    for (auto [value, n] : count) {
      if (n > best) best = n, mode = value;
    }
    EXPECT_EQ(mode, lut[v]) << "v " << v;
    EXPECT_GE(count.begin()->first, lut[v] - 1) << "v " << v;
    EXPECT_LE(count.rbegin()->first, lut[v] + 1) << "v " << v;
  }
}

TEST(SmoothscaleTest, AveragesAreas) {
  // Left half white, right half black: the middle column mixes them.
  std::vector<uint8_t> src(20 * 10 * 3, 0);
  for (int y = 0; y < 10; ++y) {
    for (int x = 0; x < 10; ++x) {
      for (int c = 0; c < 3; ++c) src[(y * 20 + x) * 3 + c] = 250;
    }
  }
  std::vector<uint8_t> dst(3 * 2 * 3);
  SmoothscaleShrink(src.data(), 20, 10, dst.data(), 3, 2);
  EXPECT_NEAR(dst[0], 250, 3);  // col 0: all white
  EXPECT_NEAR(dst[3], 125, 3);  // col 1: half
  EXPECT_EQ(dst[6], 0);         // col 2: black
}

}  // namespace
}  // namespace xgdrl::env
