// SceneRenderer: turns a Scene into the images an agent and a person see.
//
//   auto r = SceneRenderer::Create();          // OSMesa backend by default
//   std::vector<uint8_t> obs(kStateBytes);
//   (*r)->RenderState(scene, obs.data());      // 96x96x3 RGB, HxWx3
//
// The state image matches Gymnasium CarRacing-v3's state_pixels: the same
// camera (car at column 48, row 72, facing up), field of view (61.7 x 49.4
// world units at full zoom), zoom-in during the first second, colours,
// indicator bar (rows 84-95) and score digits, anti-aliased like pygame's
// smoothscale of a 1000x800 drawing. Rendering is a pure function of the
// Scene: the same Scene gives bitwise the same image.
//
// Not thread-safe: one renderer per thread (each owns its GL context).
#ifndef XGDRL_ENV_RENDER_RENDERER_H_
#define XGDRL_ENV_RENDER_RENDERER_H_

#include <cstdint>
#include <memory>
#include <string>

#include "common/status.h"
#include "env/scene.h"

namespace xgdrl::env {

inline constexpr int kStateWidth = 96;
inline constexpr int kStateHeight = 96;
inline constexpr int kStateBytes = kStateWidth * kStateHeight * 3;
inline constexpr int kHumanWidth = 600;
inline constexpr int kHumanHeight = 400;
inline constexpr int kHumanBytes = kHumanWidth * kHumanHeight * 3;

struct RenderOptions {
  std::string backend = "osmesa";  // canvas backend name (see canvas.h)
};

class SceneRenderer {
 public:
  virtual ~SceneRenderer() = default;

  // Fails with a clear Status when the backend is unknown or its context
  // cannot be created.
  static StatusOr<std::unique_ptr<SceneRenderer>> Create(
      const RenderOptions& options = {});

  // Writes kStateBytes bytes (96 rows x 96 columns x RGB) to out.
  virtual void RenderState(const Scene& scene, uint8_t* out) = 0;

  // Writes kHumanBytes bytes (400 rows x 600 columns x RGB): Gymnasium's
  // rgb_array view, with skid trails.
  virtual void RenderHuman(const Scene& scene, uint8_t* out) = 0;
};

}  // namespace xgdrl::env

#endif  // XGDRL_ENV_RENDER_RENDERER_H_
