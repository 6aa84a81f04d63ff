#include "env/render/canvas.h"

#include <algorithm>

#include "env/render/osmesa_canvas.h"

namespace xgdrl::env {

Canvas::Canvas(int width, int height, int supersample)
    : width_(width), height_(height), supersample_(supersample) {
  // sum of ss*ss samples -> rounded mean: a table lookup instead of an
  // integer division per byte (which cost ~100 us per 96x96 frame).
  average_.resize(static_cast<size_t>(255 * supersample * supersample + 1));
  std::array<uint8_t, 256> identity;
  for (int v = 0; v < 256; ++v) identity[v] = static_cast<uint8_t>(v);
  SetOutputLut(identity);
}

void Canvas::Clear(Rgb color) {
  clear_ = color;
  vertices_.clear();
  queued_polygons_ = 0;
  transform_ = Affine2();
}

void Canvas::FillPolygon(const Vec2* pts, int n, Rgb color) {
  XG_CHECK(n >= 3) << "a polygon needs 3 vertices, got " << n;
  // Transform into supersampled pixels once; the same points serve the cull
  // test and the triangle fan.
  constexpr int kMaxVertices = 16;
  XG_CHECK(n <= kMaxVertices) << "polygon with " << n << " vertices";
  Vec2 p[kMaxVertices];
  const float ss = static_cast<float>(supersample_);
  float min_x = 1e30f, max_x = -1e30f, min_y = 1e30f, max_y = -1e30f;
  for (int i = 0; i < n; ++i) {
    p[i] = transform_.Apply(pts[i]);
    p[i].x *= ss;
    p[i].y *= ss;
    min_x = std::min(min_x, p[i].x);
    max_x = std::max(max_x, p[i].x);
    min_y = std::min(min_y, p[i].y);
    max_y = std::max(max_y, p[i].y);
  }
  if (max_x <= 0 || max_y <= 0 || min_x >= width_ * ss ||
      min_y >= height_ * ss || max_x - min_x <= 0 || max_y - min_y <= 0) {
    return;
  }
  const Vertex v0{p[0].x, p[0].y, {color.r, color.g, color.b, 255}};
  for (int i = 1; i + 1 < n; ++i) {
    vertices_.push_back(v0);
    vertices_.push_back({p[i].x, p[i].y, {color.r, color.g, color.b, 255}});
    vertices_.push_back(
        {p[i + 1].x, p[i + 1].y, {color.r, color.g, color.b, 255}});
  }
  ++queued_polygons_;
}

void Canvas::SetOutputLut(const std::array<uint8_t, 256>& lut) {
  const int samples = supersample_ * supersample_;
  for (int sum = 0; sum <= 255 * samples; ++sum) {
    average_[sum] = lut[(sum + samples / 2) / samples];
  }
}

void Canvas::ReadRgb(uint8_t* out) {
  const uint8_t* rgba = Draw(clear_, vertices_);
  const int ss = supersample_;
  const size_t src_stride = static_cast<size_t>(width_) * ss * 4;
  if (ss == 2) {
    // The default state path: a straight 2x2 loop the compiler keeps in
    // registers (the generic loop below is ~3x slower).
    for (int row = 0; row < height_; ++row) {
      const uint8_t* a = rgba + 2 * row * src_stride;
      const uint8_t* b = a + src_stride;
      uint8_t* dst = out + static_cast<size_t>(row) * width_ * 3;
      for (int col = 0; col < width_; ++col, a += 8, b += 8, dst += 3) {
        dst[0] = average_[a[0] + a[4] + b[0] + b[4]];
        dst[1] = average_[a[1] + a[5] + b[1] + b[5]];
        dst[2] = average_[a[2] + a[6] + b[2] + b[6]];
      }
    }
    return;
  }
  // Generic box average: sum each block of ss rows into `sums`, then map.
  std::vector<uint32_t>& sums = row_sums_;
  sums.resize(static_cast<size_t>(width_) * 3);
  for (int row = 0; row < height_; ++row) {
    std::fill(sums.begin(), sums.end(), 0u);
    for (int k = 0; k < ss; ++k) {
      const uint8_t* src =
          rgba + static_cast<size_t>(row * ss + k) * src_stride;
      for (int col = 0; col < width_; ++col) {
        uint32_t r = 0, g = 0, b = 0;
        for (int m = 0; m < ss; ++m, src += 4) {
          r += src[0];
          g += src[1];
          b += src[2];
        }
        sums[3 * col + 0] += r;
        sums[3 * col + 1] += g;
        sums[3 * col + 2] += b;
      }
    }
    uint8_t* dst = out + static_cast<size_t>(row) * width_ * 3;
    for (int i = 0; i < width_ * 3; ++i) dst[i] = average_[sums[i]];
  }
}

StatusOr<std::unique_ptr<Canvas>> CreateCanvas(const CanvasOptions& options) {
  if (options.width < 1 || options.height < 1 || options.width > 4096 ||
      options.height > 4096) {
    return InvalidArgumentError("canvas size " + std::to_string(options.width) +
                                "x" + std::to_string(options.height) +
                                " is outside 1..4096");
  }
  if (options.supersample < 1 || options.supersample > 8) {
    return InvalidArgumentError("canvas supersample " +
                                std::to_string(options.supersample) +
                                " is outside 1..8");
  }
  if (options.backend == "osmesa") return CreateOsmesaCanvas(options);
  return InvalidArgumentError("unknown canvas backend '" + options.backend +
                              "' (known: osmesa)");
}

}  // namespace xgdrl::env
