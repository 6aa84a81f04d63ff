#include "env/render/osmesa_canvas.h"

#include <GL/osmesa.h>
// osmesa.h includes GL/gl.h (types and constants only: every call goes
// through the table below).
#include <dlfcn.h>

#include <cstdlib>
#include <mutex>
#include <type_traits>
#include <vector>

namespace xgdrl::env {
namespace {

// libOSMesa is opened on the first OSMesa canvas, not linked: linking it
// maps Mesa and LLVM (about 45 MB resident, relocated at start) into every
// process, including actors that draw their states with the "cpu" canvas.
struct OsmesaApi {
  decltype(&OSMesaCreateContextExt) CreateContextExt = nullptr;
  decltype(&OSMesaDestroyContext) DestroyContext = nullptr;
  decltype(&OSMesaMakeCurrent) MakeCurrent = nullptr;
  decltype(&OSMesaGetCurrentContext) GetCurrentContext = nullptr;
  decltype(&OSMesaPixelStore) PixelStore = nullptr;
  decltype(&glViewport) Viewport = nullptr;
  decltype(&glMatrixMode) MatrixMode = nullptr;
  decltype(&glLoadIdentity) LoadIdentity = nullptr;
  decltype(&glOrtho) Ortho = nullptr;
  decltype(&glDisable) Disable = nullptr;
  decltype(&glShadeModel) ShadeModel = nullptr;
  decltype(&glEnableClientState) EnableClientState = nullptr;
  decltype(&glGetError) GetError = nullptr;
  decltype(&glClearColor) ClearColor = nullptr;
  decltype(&glClear) Clear = nullptr;
  decltype(&glVertexPointer) VertexPointer = nullptr;
  decltype(&glColorPointer) ColorPointer = nullptr;
  decltype(&glDrawArrays) DrawArrays = nullptr;
  decltype(&glFinish) Finish = nullptr;
};

// The table, loaded once; Unavailable (with dlerror's text) if the library
// or a symbol is missing.
StatusOr<const OsmesaApi*> LoadOsmesa() {
  static OsmesaApi api;
  static Status status;
  static std::once_flag once;
  std::call_once(once, [] {
    void* lib = nullptr;
    for (const char* name : {"libOSMesa.so.8", "libOSMesa.so"}) {
      lib = dlopen(name, RTLD_NOW | RTLD_LOCAL);
      if (lib != nullptr) break;
    }
    if (lib == nullptr) {
      status =
          UnavailableError(std::string("cannot load libOSMesa: ") + dlerror());
      return;
    }
    // Never dlclosed: contexts may outlive any one canvas.
    auto load = [&](auto* fn, const char* symbol) {
      *fn = reinterpret_cast<std::remove_pointer_t<decltype(fn)>>(
          dlsym(lib, symbol));
      if (*fn == nullptr && status.ok()) {
        status = UnavailableError(std::string("libOSMesa lacks ") + symbol);
      }
    };
    load(&api.CreateContextExt, "OSMesaCreateContextExt");
    load(&api.DestroyContext, "OSMesaDestroyContext");
    load(&api.MakeCurrent, "OSMesaMakeCurrent");
    load(&api.GetCurrentContext, "OSMesaGetCurrentContext");
    load(&api.PixelStore, "OSMesaPixelStore");
    load(&api.Viewport, "glViewport");
    load(&api.MatrixMode, "glMatrixMode");
    load(&api.LoadIdentity, "glLoadIdentity");
    load(&api.Ortho, "glOrtho");
    load(&api.Disable, "glDisable");
    load(&api.ShadeModel, "glShadeModel");
    load(&api.EnableClientState, "glEnableClientState");
    load(&api.GetError, "glGetError");
    load(&api.ClearColor, "glClearColor");
    load(&api.Clear, "glClear");
    load(&api.VertexPointer, "glVertexPointer");
    load(&api.ColorPointer, "glColorPointer");
    load(&api.DrawArrays, "glDrawArrays");
    load(&api.Finish, "glFinish");
  });
  if (!status.ok()) return status;
  return &api;
}

class OsmesaCanvas : public Canvas {
 public:
  OsmesaCanvas(int width, int height, int supersample, const OsmesaApi* gl,
               OSMesaContext context)
      : Canvas(width, height, supersample),
        gl_(gl),
        context_(context),
        buffer_w_(width * supersample),
        buffer_h_(height * supersample),
        buffer_(static_cast<size_t>(buffer_w_) * buffer_h_ * 4) {}

  ~OsmesaCanvas() override { gl_->DestroyContext(context_); }

  // Binds the context to this thread and sets the fixed GL state.
  Status Init() {
    XG_RETURN_IF_ERROR(MakeCurrent());
    // Row 0 of buffer_ is the top row, matching the y-down pixel frame.
    gl_->PixelStore(OSMESA_Y_UP, 0);
    gl_->Viewport(0, 0, buffer_w_, buffer_h_);
    gl_->MatrixMode(GL_PROJECTION);
    gl_->LoadIdentity();
    gl_->Ortho(0, buffer_w_, buffer_h_, 0, -1, 1);
    gl_->MatrixMode(GL_MODELVIEW);
    gl_->LoadIdentity();
    gl_->Disable(GL_DEPTH_TEST);
    gl_->Disable(GL_DITHER);
    gl_->Disable(GL_BLEND);
    gl_->Disable(GL_CULL_FACE);
    gl_->ShadeModel(GL_FLAT);
    gl_->EnableClientState(GL_VERTEX_ARRAY);
    gl_->EnableClientState(GL_COLOR_ARRAY);
    if (gl_->GetError() != GL_NO_ERROR) {
      return UnavailableError("OSMesa: GL state setup failed");
    }
    return Status::Ok();
  }

 protected:
  const uint8_t* Draw(Rgb clear, const std::vector<Vertex>& vertices) override {
    // Several canvases may share a thread: rebind only when needed.
    if (gl_->GetCurrentContext() != context_) {
      Status s = MakeCurrent();
      XG_CHECK(s.ok()) << s.ToString();
    }
    gl_->ClearColor(clear.r / 255.0f, clear.g / 255.0f, clear.b / 255.0f, 1.0f);
    gl_->Clear(GL_COLOR_BUFFER_BIT);
    if (!vertices.empty()) {
      gl_->VertexPointer(2, GL_FLOAT, sizeof(Vertex), &vertices[0].x);
      gl_->ColorPointer(4, GL_UNSIGNED_BYTE, sizeof(Vertex), vertices[0].rgba);
      gl_->DrawArrays(GL_TRIANGLES, 0, static_cast<GLsizei>(vertices.size()));
    }
    // The gallium frontend copies its render target into buffer_ here.
    gl_->Finish();
    return buffer_.data();
  }

 private:
  Status MakeCurrent() {
    if (!gl_->MakeCurrent(context_, buffer_.data(), GL_UNSIGNED_BYTE, buffer_w_,
                          buffer_h_)) {
      return UnavailableError("OSMesaMakeCurrent failed for a " +
                              std::to_string(buffer_w_) + "x" +
                              std::to_string(buffer_h_) + " buffer");
    }
    return Status::Ok();
  }

  const OsmesaApi* gl_;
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
  XG_ASSIGN_OR_RETURN(const OsmesaApi* gl, LoadOsmesa());
  OSMesaContext context =
      gl->CreateContextExt(OSMESA_RGBA, /*depthBits=*/0, /*stencilBits=*/0,
                           /*accumBits=*/0, /*sharelist=*/nullptr);
  if (context == nullptr) {
    return UnavailableError(
        "OSMesaCreateContextExt failed (is this Mesa built with OSMesa?)");
  }
  auto canvas = std::make_unique<OsmesaCanvas>(
      options.width, options.height, options.supersample, gl, context);
  XG_RETURN_IF_ERROR(canvas->Init());
  return std::unique_ptr<Canvas>(std::move(canvas));
}

}  // namespace xgdrl::env
