// The "osmesa" canvas backend (see canvas.h). Internal to env/render: callers
// use CreateCanvas. This header keeps GL types out too; only the .cc sees them.
#ifndef XGDRL_ENV_RENDER_OSMESA_CANVAS_H_
#define XGDRL_ENV_RENDER_OSMESA_CANVAS_H_

#include <memory>

#include "common/status.h"
#include "env/render/canvas.h"

namespace xgdrl::env {

// Unavailable if OSMesa cannot create or bind a context (e.g. a Mesa build
// without OSMesa's gallium frontend).
StatusOr<std::unique_ptr<Canvas>> CreateOsmesaCanvas(
    const CanvasOptions& options);

}  // namespace xgdrl::env

#endif  // XGDRL_ENV_RENDER_OSMESA_CANVAS_H_
