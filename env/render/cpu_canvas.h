// The "cpu" canvas backend (see canvas.h): a scanline rasteriser in plain
// C++, for the 96x96 state image where a GL context's setup, JIT-compiled
// shaders and read-back cost more than the drawing itself. Internal to
// env/render: callers use CreateCanvas.
//
// Same sampling as the GL backend: a sample (the centre of a supersampled
// pixel) is covered when it lies inside the triangle, with the top-left rule
// on ties (spans are half-open on the right and at the bottom), so triangles
// that share an edge leave no seam and cover no sample twice. Each shared
// edge is evaluated from its endpoints in one canonical order, which keeps
// that true in floating point.
#ifndef XGDRL_ENV_RENDER_CPU_CANVAS_H_
#define XGDRL_ENV_RENDER_CPU_CANVAS_H_

#include <memory>

#include "common/status.h"
#include "env/render/canvas.h"

namespace xgdrl::env {

// Never fails for options CreateCanvas accepted (no context to create).
StatusOr<std::unique_ptr<Canvas>> CreateCpuCanvas(const CanvasOptions& options);

}  // namespace xgdrl::env

#endif  // XGDRL_ENV_RENDER_CPU_CANVAS_H_
