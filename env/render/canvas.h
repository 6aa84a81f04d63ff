// Canvas: a small drawing-only surface for flat-coloured convex polygons.
//
//   XG_ASSIGN_OR_RETURN(auto canvas, CreateCanvas({"osmesa", 96, 96, 2}));
//   canvas->Clear(kBgColor);                  // starts a frame
//   canvas->SetTransform(world_to_pixels);    // optional, identity by default
//   canvas->FillPolygon(pts, 4, kRoadColor);  // queued, culled on the CPU
//   canvas->ReadRgb(out);                     // draws the queue, h x w x RGB
//
// Coordinates: output pixels, x right, y down; pixel (col i, row j) covers
// [i, i+1) x [j, j+1). SetTransform maps the caller's coordinates (e.g.
// world units) to those pixel coordinates.
//
// Anti-aliasing: the backend draws hard-edged polygons (sampled at sample
// centres, no seams between polygons that share an edge) at `supersample`
// times the output size in each axis, and ReadRgb returns the box average of
// each supersample x supersample block, rounded to nearest. With supersample
// 1 the image is aliased (one sample at each pixel centre).
//
// Polygons are drawn in call order (painter's algorithm). Nothing is drawn
// until ReadRgb, which sends the whole queue in one batch. Polygons whose
// bounding box misses the canvas are dropped when queued.
//
// Backends (CanvasOptions::backend):
//   "osmesa": Mesa's off-screen GL (llvmpipe/softpipe). Before the first
//             context it sets LP_NUM_THREADS=0 (unless already set), so
//             llvmpipe rasterises in the calling thread: one core per canvas.
//   "cpu":    a scanline rasteriser in plain C++ (cpu_canvas.h), the same
//             sampling rule; no context, no shader JIT, no read-back.
// GL/OSMesa types never appear in this header, so another backend (EGL
// surfaceless, say) can slot in under a new name.
//
// Not thread-safe: use a canvas from one thread at a time. Several canvases
// may live in one thread.
#ifndef XGDRL_ENV_RENDER_CANVAS_H_
#define XGDRL_ENV_RENDER_CANVAS_H_

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "common/status.h"
#include "env/scene.h"

namespace xgdrl::env {

// x' = xx*x + xy*y + tx; y' = yx*x + yy*y + ty.
struct Affine2 {
  double xx = 1, xy = 0, tx = 0;
  double yx = 0, yy = 1, ty = 0;

  Vec2 Apply(Vec2 p) const {
    return {static_cast<float>(xx * p.x + xy * p.y + tx),
            static_cast<float>(yx * p.x + yy * p.y + ty)};
  }
};

struct CanvasOptions {
  std::string backend = "osmesa";
  int width = 96;       // output pixels
  int height = 96;      // output pixels
  int supersample = 1;  // samples per output pixel along each axis, 1..8
};

class Canvas {
 public:
  virtual ~Canvas() = default;

  int width() const { return width_; }
  int height() const { return height_; }
  int supersample() const { return supersample_; }

  // Starts a frame: drops queued polygons, the frame starts as `color`.
  // Resets the transform to identity.
  void Clear(Rgb color);

  void SetTransform(const Affine2& transform) { transform_ = transform; }
  const Affine2& transform() const { return transform_; }

  // Queues a convex polygon (n >= 3 vertices, either winding) mapped by the
  // current transform. Polygons outside the canvas are not queued.
  void FillPolygon(const Vec2* pts, int n, Rgb color);

  // Polygons queued since Clear (after culling).
  int queued_polygons() const { return queued_polygons_; }

  // Maps every averaged channel value v to lut[v] in ReadRgb (default: the
  // identity). Lets a caller fold a tone table into the averaging pass.
  void SetOutputLut(const std::array<uint8_t, 256>& lut);

  // Draws the queued polygons and writes height x width x 3 bytes (RGB,
  // rows top first) to out. The queue stays; call Clear for a new frame.
  void ReadRgb(uint8_t* out);

 protected:
  // One triangle corner in supersampled pixel coordinates.
  struct Vertex {
    float x, y;
    uint8_t rgba[4];
  };

  Canvas(int width, int height, int supersample);

  // Draws `vertices` (triangles, in order) over a frame cleared to `clear`
  // and returns the supersampled RGBA image: (height*ss) rows of
  // (width*ss*4) bytes, top row first. Valid until the next call.
  virtual const uint8_t* Draw(Rgb clear,
                              const std::vector<Vertex>& vertices) = 0;

 private:
  // One output row of the 2x2 box average (sample rows a and b).
  void AverageRow2x2(const uint8_t* a, const uint8_t* b, uint8_t* dst) const;

  int width_;
  int height_;
  int supersample_;
  Affine2 transform_;
  Rgb clear_;
  std::vector<Vertex> vertices_;
  int queued_polygons_ = 0;
  std::array<uint8_t, 256> lut_;    // SetOutputLut's table
  std::vector<uint8_t> average_;    // sample sum -> lut_[rounded mean]
  std::vector<uint32_t> row_sums_;  // ReadRgb scratch
};

// True for the names CreateCanvas knows; the list for error messages.
bool IsCanvasBackend(const std::string& name);
std::string KnownCanvasBackends();

// Creates a canvas; InvalidArgument for an unknown backend or bad sizes,
// Unavailable when the backend's context cannot be created.
StatusOr<std::unique_ptr<Canvas>> CreateCanvas(const CanvasOptions& options);

}  // namespace xgdrl::env

#endif  // XGDRL_ENV_RENDER_CANVAS_H_
