#include "env/render/osmesa_canvas.h"

#include <GL/osmesa.h>
// osmesa.h includes GL/gl.h.

#include <cstdlib>
#include <vector>

namespace xgdrl::env {
namespace {

class OsmesaCanvas : public Canvas {
 public:
  OsmesaCanvas(int width, int height, int supersample, OSMesaContext context)
      : Canvas(width, height, supersample),
        context_(context),
        buffer_w_(width * supersample),
        buffer_h_(height * supersample),
        buffer_(static_cast<size_t>(buffer_w_) * buffer_h_ * 4) {}

  ~OsmesaCanvas() override { OSMesaDestroyContext(context_); }

  // Binds the context to this thread and sets the fixed GL state.
  Status Init() {
    XG_RETURN_IF_ERROR(MakeCurrent());
    // Row 0 of buffer_ is the top row, matching the y-down pixel frame.
    OSMesaPixelStore(OSMESA_Y_UP, 0);
    glViewport(0, 0, buffer_w_, buffer_h_);
    glMatrixMode(GL_PROJECTION);
    glLoadIdentity();
    glOrtho(0, buffer_w_, buffer_h_, 0, -1, 1);
    glMatrixMode(GL_MODELVIEW);
    glLoadIdentity();
    glDisable(GL_DEPTH_TEST);
    glDisable(GL_DITHER);
    glDisable(GL_BLEND);
    glDisable(GL_CULL_FACE);
    glShadeModel(GL_FLAT);
    glEnableClientState(GL_VERTEX_ARRAY);
    glEnableClientState(GL_COLOR_ARRAY);
    if (glGetError() != GL_NO_ERROR) {
      return UnavailableError("OSMesa: GL state setup failed");
    }
    return Status::Ok();
  }

 protected:
  const uint8_t* Draw(Rgb clear, const std::vector<Vertex>& vertices) override {
    // Several canvases may share a thread: rebind only when needed.
    if (OSMesaGetCurrentContext() != context_) {
      Status s = MakeCurrent();
      XG_CHECK(s.ok()) << s.ToString();
    }
    glClearColor(clear.r / 255.0f, clear.g / 255.0f, clear.b / 255.0f, 1.0f);
    glClear(GL_COLOR_BUFFER_BIT);
    if (!vertices.empty()) {
      glVertexPointer(2, GL_FLOAT, sizeof(Vertex), &vertices[0].x);
      glColorPointer(4, GL_UNSIGNED_BYTE, sizeof(Vertex), vertices[0].rgba);
      glDrawArrays(GL_TRIANGLES, 0, static_cast<GLsizei>(vertices.size()));
    }
    // The gallium frontend copies its render target into buffer_ here.
    glFinish();
    return buffer_.data();
  }

 private:
  Status MakeCurrent() {
    if (!OSMesaMakeCurrent(context_, buffer_.data(), GL_UNSIGNED_BYTE,
                           buffer_w_, buffer_h_)) {
      return UnavailableError("OSMesaMakeCurrent failed for a " +
                              std::to_string(buffer_w_) + "x" +
                              std::to_string(buffer_h_) + " buffer");
    }
    return Status::Ok();
  }

  OSMesaContext context_;
  int buffer_w_;
  int buffer_h_;
  std::vector<uint8_t> buffer_;
};

}  // namespace

StatusOr<std::unique_ptr<Canvas>> CreateOsmesaCanvas(
    const CanvasOptions& options) {
  // llvmpipe reads LP_NUM_THREADS once, when the first context creates its
  // screen. 0 = rasterise in the calling thread (the 1-core-per-actor
  // budget). A value set by the user wins (overwrite = 0).
  setenv("LP_NUM_THREADS", "0", 0);
  OSMesaContext context =
      OSMesaCreateContextExt(OSMESA_RGBA, /*depthBits=*/0, /*stencilBits=*/0,
                             /*accumBits=*/0, /*sharelist=*/nullptr);
  if (context == nullptr) {
    return UnavailableError(
        "OSMesaCreateContextExt failed (is this Mesa built with OSMesa?)");
  }
  auto canvas = std::make_unique<OsmesaCanvas>(options.width, options.height,
                                               options.supersample, context);
  XG_RETURN_IF_ERROR(canvas->Init());
  return std::unique_ptr<Canvas>(std::move(canvas));
}

}  // namespace xgdrl::env
