#include "env/render/cpu_canvas.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <utility>
#include <vector>

namespace xgdrl::env {
namespace {

struct Point {
  float x, y;
};

// An edge with its endpoints in one order (by y, then x), so the two
// triangles sharing it compute the same x at every row; the slope is taken
// once per triangle, not per row.
struct Edge {
  Point a;
  float slope = 0;  // dx/dy; 0 for a horizontal edge
  Edge(Point p, Point q) {
    if (q.y < p.y || (q.y == p.y && q.x < p.x)) std::swap(p, q);
    a = p;
    const float dy = q.y - p.y;
    if (dy != 0) slope = (q.x - p.x) / dy;
  }
  float XAt(float y) const { return a.x + (y - a.y) * slope; }
};

// First sample index whose centre (i + 0.5) is >= v: ceil(v - 0.5).
inline int FirstSampleAtOrAfter(float v) {
  return static_cast<int>(std::ceil(v - 0.5f));
}

class CpuCanvas : public Canvas {
 public:
  CpuCanvas(int width, int height, int supersample)
      : Canvas(width, height, supersample),
        buffer_w_(width * supersample),
        buffer_h_(height * supersample),
        buffer_(static_cast<size_t>(buffer_w_) * buffer_h_) {}

 protected:
  const uint8_t* Draw(Rgb clear, const std::vector<Vertex>& vertices) override {
    std::fill(buffer_.begin(), buffer_.end(), Pack(clear.r, clear.g, clear.b));
    for (size_t i = 0; i + 2 < vertices.size(); i += 3) {
      FillTriangle(&vertices[i]);
    }
    return reinterpret_cast<const uint8_t*>(buffer_.data());
  }

 private:
  // RGBA bytes in memory order, whatever the host's endianness.
  static uint32_t Pack(uint8_t r, uint8_t g, uint8_t b) {
    const uint8_t bytes[4] = {r, g, b, 255};
    uint32_t v;
    std::memcpy(&v, bytes, 4);
    return v;
  }

  // Fills the samples of one triangle (flat colour: the first vertex's, as
  // GL_FLAT takes the provoking vertex; all three carry the same colour).
  void FillTriangle(const Vertex* v) {
    Point p[3] = {{v[0].x, v[0].y}, {v[1].x, v[1].y}, {v[2].x, v[2].y}};
    // Sort by y (ties by x) so p[0]-p[2] is the long edge.
    auto less = [](Point a, Point b) {
      return a.y < b.y || (a.y == b.y && a.x < b.x);
    };
    if (less(p[1], p[0])) std::swap(p[0], p[1]);
    if (less(p[2], p[1])) std::swap(p[1], p[2]);
    if (less(p[1], p[0])) std::swap(p[0], p[1]);
    const int row_begin = std::max(0, FirstSampleAtOrAfter(p[0].y));
    const int row_end = std::min(buffer_h_, FirstSampleAtOrAfter(p[2].y));
    if (row_begin >= row_end) return;
    const uint32_t color = Pack(v[0].rgba[0], v[0].rgba[1], v[0].rgba[2]);
    const Edge long_edge(p[0], p[2]), upper(p[0], p[1]), lower(p[1], p[2]);
    for (int row = row_begin; row < row_end; ++row) {
      const float y = static_cast<float>(row) + 0.5f;
      const float x_long = long_edge.XAt(y);
      const float x_short = y < p[1].y ? upper.XAt(y) : lower.XAt(y);
      const float left = std::min(x_long, x_short);
      const float right = std::max(x_long, x_short);
      const int col_begin = std::max(0, FirstSampleAtOrAfter(left));
      const int col_end = std::min(buffer_w_, FirstSampleAtOrAfter(right));
      if (col_begin >= col_end) continue;
      uint32_t* dst = buffer_.data() + static_cast<size_t>(row) * buffer_w_;
      std::fill(dst + col_begin, dst + col_end, color);
    }
  }

  int buffer_w_;
  int buffer_h_;
  std::vector<uint32_t> buffer_;  // RGBA samples, top row first
};

}  // namespace

StatusOr<std::unique_ptr<Canvas>> CreateCpuCanvas(
    const CanvasOptions& options) {
  return std::unique_ptr<Canvas>(
      new CpuCanvas(options.width, options.height, options.supersample));
}

}  // namespace xgdrl::env
