// SceneRenderer: turns a Scene into the images an agent and a person see.
//
//   auto r = SceneRenderer::Create();          // backends: RenderOptions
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
// Geometry is drawn in the 1000x800 "surface" frame of Gymnasium (post-flip,
// y down) and scaled to the output: x * w/1000, y * h/800. Vertices are not
// snapped to integers as pygame does (a <= 0.1 state-pixel shift), and the
// score uses 7-segment digits of freesansbold-42's size and place, not its
// glyphs.
//
// The human view's canvas is created on the first RenderHuman, so a
// renderer that only draws states never starts the human backend (with the
// "cpu" state backend, no GL context exists at all).
//
// Not thread-safe: one renderer per thread (each owns its canvases).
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
  // Canvas backends (canvas.h). The 96x96 state is drawn by the "cpu"
  // scanline rasteriser by default (~2.5x faster than "osmesa", to a mean
  // abs diff of 0.0006/255: tests/env/state_backend_parity_test.cc); the
  // 600x400 view and the videos stay on OSMesa.
  std::string state_backend = "cpu";
  std::string human_backend = "osmesa";
  // Samples per output pixel along each axis. Gymnasium's state pixel is the
  // mean of ~10.4 x 8.3 pixels of a 1000x800 drawing; 2x2 puts the mean
  // absolute difference to that at ~0.5/255 (3x3: ~0.3/255, at ~1.6x the
  // cost; tests/render checks < 3/255).
  int state_supersample = 2;
  int human_supersample = 2;
  // Applies smoothscale's truncation (flat colours ~2 lower, e.g. bg 204 ->
  // 202) through a per-value table (render/smoothscale.h). Off: the plain
  // rounded area average (what cv::resize INTER_AREA of a 1000x800 drawing
  // gives).
  bool smoothscale_offset = true;
};

class Canvas;  // env/render/canvas.h

class SceneRenderer {
 public:
  virtual ~SceneRenderer() = default;

  // Fails with a clear Status when a backend is unknown or the state
  // canvas cannot be created.
  static StatusOr<std::unique_ptr<SceneRenderer>> Create(
      const RenderOptions& options = {});

  // Writes kStateBytes bytes (96 rows x 96 columns x RGB) to out.
  virtual void RenderState(const Scene& scene, uint8_t* out) = 0;

  // Writes kHumanBytes bytes (400 rows x 600 columns x RGB): Gymnasium's
  // rgb_array view, with skid trails. Creating the human canvas (first
  // call) may fail; later calls do not.
  virtual Status RenderHuman(const Scene& scene, uint8_t* out) = 0;
};

// Queues the scene's frame on `canvas` (after Clear; ReadRgb is the caller's),
// scaled from the 1000x800 surface to the canvas size. The building block of
// both views, and of high-resolution reference renders (tests).
void DrawSceneOnCanvas(const Scene& scene, bool draw_skids, Canvas* canvas);

}  // namespace xgdrl::env

#endif  // XGDRL_ENV_RENDER_RENDERER_H_
