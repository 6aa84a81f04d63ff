#include "env/render/canvas.h"

#include <gtest/gtest.h>

#include <array>
#include <cstdlib>
#include <random>
#include <vector>

namespace xgdrl::env {

// Readable failure messages for colours (found by ADL).
inline void PrintTo(const Rgb& c, std::ostream* os) {
  *os << "(" << int(c.r) << "," << int(c.g) << "," << int(c.b) << ")";
}

namespace {

std::unique_ptr<Canvas> MakeCanvas(int w, int h, int ss,
                                   const std::string& backend = "osmesa") {
  auto canvas = CreateCanvas({backend, w, h, ss});
  EXPECT_TRUE(canvas.ok()) << canvas.status();
  return std::move(canvas).value();
}

void Rect(Canvas* c, float x0, float y0, float x1, float y1, Rgb color) {
  const Vec2 p[4] = {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
  c->FillPolygon(p, 4, color);
}

Rgb At(const std::vector<uint8_t>& img, int w, int col, int row) {
  const uint8_t* p = &img[(row * w + col) * 3];
  return {p[0], p[1], p[2]};
}

TEST(CanvasTest, RejectsUnknownBackendAndBadSizes) {
  auto unknown = CreateCanvas({"vulkan", 8, 8, 1});
  EXPECT_EQ(unknown.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(unknown.status().message().find("vulkan"), std::string::npos);
  EXPECT_EQ(CreateCanvas({"osmesa", 0, 8, 1}).status().code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(CreateCanvas({"osmesa", 8, 8, 9}).status().code(),
            StatusCode::kInvalidArgument);
}

TEST(CanvasTest, SetsLlvmpipeSingleThreaded) {
  auto canvas = MakeCanvas(4, 4, 1);
  const char* threads = std::getenv("LP_NUM_THREADS");
  ASSERT_NE(threads, nullptr);
  EXPECT_STREQ(threads, "0");
}

// The behaviour every backend must share.
class CanvasBackendTest : public ::testing::TestWithParam<std::string> {
 protected:
  std::unique_ptr<Canvas> MakeCanvas(int w, int h, int ss) {
    return ::xgdrl::env::MakeCanvas(w, h, ss, GetParam());
  }
};

TEST_P(CanvasBackendTest, PixelFrameIsYDownTopRowFirst) {
  auto c = MakeCanvas(16, 8, 1);
  c->Clear({10, 20, 30});
  Rect(c.get(), 0, 0, 4, 2, {255, 0, 0});  // top-left 4x2 pixels
  std::vector<uint8_t> img(16 * 8 * 3);
  c->ReadRgb(img.data());
  EXPECT_EQ(At(img, 16, 0, 0), (Rgb{255, 0, 0}));
  EXPECT_EQ(At(img, 16, 3, 1), (Rgb{255, 0, 0}));
  EXPECT_EQ(At(img, 16, 4, 0), (Rgb{10, 20, 30}));
  EXPECT_EQ(At(img, 16, 0, 2), (Rgb{10, 20, 30}));
  EXPECT_EQ(At(img, 16, 15, 7), (Rgb{10, 20, 30}));
}

TEST_P(CanvasBackendTest, PaintsInOrderWithTransformAndNoSeams) {
  auto c = MakeCanvas(10, 10, 1);
  c->Clear({0, 0, 0});
  Affine2 scale2;  // caller units of 2 pixels
  scale2.xx = 2;
  scale2.yy = 2;
  c->SetTransform(scale2);
  Rect(c.get(), 0, 0, 5, 5, {0, 0, 255});
  // Two quads sharing the slanted edge (1,0)-(4,5): together they cover
  // [0,5]^2 again; a seam would leave the blue showing through.
  const Vec2 left[4] = {{0, 0}, {1, 0}, {4, 5}, {0, 5}};
  const Vec2 right[4] = {{1, 0}, {5, 0}, {5, 5}, {4, 5}};
  c->FillPolygon(left, 4, {0, 255, 0});
  c->FillPolygon(right, 4, {0, 255, 0});
  std::vector<uint8_t> img(10 * 10 * 3);
  c->ReadRgb(img.data());
  for (int row = 0; row < 10; ++row) {
    for (int col = 0; col < 10; ++col) {
      ASSERT_EQ(At(img, 10, col, row), (Rgb{0, 255, 0}))
          << "col " << col << " row " << row;
    }
  }
}

TEST_P(CanvasBackendTest, CullsPolygonsOutsideTheCanvas) {
  auto c = MakeCanvas(10, 10, 2);
  c->Clear({0, 0, 0});
  Rect(c.get(), 20, 0, 30, 5, {255, 255, 255});   // right of the canvas
  Rect(c.get(), -5, -5, -1, 5, {255, 255, 255});  // left
  Rect(c.get(), 2, 2, 2, 8, {255, 255, 255});     // zero width
  EXPECT_EQ(c->queued_polygons(), 0);
  Rect(c.get(), -5, -5, 1, 1, {255, 255, 255});  // overlaps a corner
  EXPECT_EQ(c->queued_polygons(), 1);
  c->Clear({0, 0, 0});
  EXPECT_EQ(c->queued_polygons(), 0);
}

TEST_P(CanvasBackendTest, SupersamplingAveragesCoverage) {
  auto c = MakeCanvas(4, 4, 2);
  c->Clear({0, 0, 0});
  Rect(c.get(), 0, 0, 0.5f, 1, {200, 100, 0});     // left half of pixel (0,0)
  Rect(c.get(), 1, 0, 1.5f, 0.5f, {200, 100, 0});  // a quarter of (1,0)
  std::vector<uint8_t> img(4 * 4 * 3);
  c->ReadRgb(img.data());
  EXPECT_EQ(At(img, 4, 0, 0), (Rgb{100, 50, 0}));
  EXPECT_EQ(At(img, 4, 1, 0), (Rgb{50, 25, 0}));
  EXPECT_EQ(At(img, 4, 2, 0), (Rgb{0, 0, 0}));
}

// The 2x2 path of ReadRgb (vectorised where the CPU has AVX-512 VBMI)
// against a plain rounded box average, through a tone table, of the same
// polygons drawn at twice the size with one sample per pixel. Width 101
// leaves a remainder after blocks of 8 pixels.
TEST_P(CanvasBackendTest, TwoByTwoAverageEqualsTheBoxAverageOfADoubleDrawing) {
  for (int w : {96, 101}) {
    const int h = 40;
    auto fine = MakeCanvas(2 * w, 2 * h, 1);
    auto coarse = MakeCanvas(w, h, 2);
    std::array<uint8_t, 256> lut;
    for (int v = 0; v < 256; ++v) lut[v] = static_cast<uint8_t>(255 - v / 2);
    coarse->SetOutputLut(lut);
    std::mt19937 rng(w);
    std::uniform_real_distribution<float> x(-5.0f, w + 5.0f),
        y(-5.0f, h + 5.0f);
    fine->Clear({200, 17, 130});
    coarse->Clear({200, 17, 130});
    Affine2 twice;
    twice.xx = twice.yy = 2;
    fine->SetTransform(twice);
    for (int i = 0; i < 60; ++i) {
      const Vec2 tri[3] = {
          {x(rng), y(rng)}, {x(rng), y(rng)}, {x(rng), y(rng)}};
      const Rgb color{static_cast<uint8_t>(rng()), static_cast<uint8_t>(rng()),
                      static_cast<uint8_t>(rng())};
      fine->FillPolygon(tri, 3, color);
      coarse->FillPolygon(tri, 3, color);
    }
    std::vector<uint8_t> big(4 * w * h * 3), got(w * h * 3);
    fine->ReadRgb(big.data());
    coarse->ReadRgb(got.data());
    for (int row = 0; row < h; ++row) {
      for (int col = 0; col < w; ++col) {
        for (int c = 0; c < 3; ++c) {
          int sum = 0;
          for (int dy = 0; dy < 2; ++dy) {
            for (int dx = 0; dx < 2; ++dx) {
              sum += big[((2 * row + dy) * 2 * w + 2 * col + dx) * 3 + c];
            }
          }
          ASSERT_EQ(got[(row * w + col) * 3 + c], lut[(sum + 2) / 4])
              << "w " << w << " col " << col << " row " << row << " c " << c;
        }
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Backends, CanvasBackendTest,
                         ::testing::Values("osmesa", "cpu"));

}  // namespace
}  // namespace xgdrl::env
