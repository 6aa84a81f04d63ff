#include "env/render/renderer.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>

#include "env/car_geometry.h"
#include "env/render/canvas.h"
#include "env/render/smoothscale.h"

namespace xgdrl::env {
namespace {

// Gymnasium's drawing surface and constants (car_racing.md 1, 6.1, 6.3).
constexpr double kSurfaceW = 1000;
constexpr double kSurfaceH = 800;
constexpr double kPlayfield = 2000.0 / 6.0;
constexpr double kGrassDim = kPlayfield / 20.0;
constexpr double kIndicatorS = kSurfaceW / 40.0;  // 25
constexpr double kIndicatorH = kSurfaceH / 40.0;  // 20
constexpr Rgb kBlack{0, 0, 0};
constexpr Rgb kWhite{255, 255, 255};
constexpr Rgb kMudColor{102, 102, 0};

Affine2 Compose(const Affine2& a, const Affine2& b) {  // a after b
  Affine2 r;
  r.xx = a.xx * b.xx + a.xy * b.yx;
  r.xy = a.xx * b.xy + a.xy * b.yy;
  r.tx = a.xx * b.tx + a.xy * b.ty + a.tx;
  r.yx = a.yx * b.xx + a.yy * b.yx;
  r.yy = a.yx * b.xy + a.yy * b.yy;
  r.ty = a.yx * b.tx + a.yy * b.ty + a.ty;
  return r;
}

// Body frame -> world frame.
Affine2 PoseTransform(const Pose& pose) {
  const double c = std::cos(pose.angle), s = std::sin(pose.angle);
  return {c, -s, pose.position.x, s, c, pose.position.y};
}

// World -> surface: S = R(angle)(zoom (P - car)) + (500, 200), then the
// vertical flip y -> 800 - y, with angle = -hull.angle (car_racing.md 6.1).
Affine2 WorldToSurface(const Scene& scene) {
  const double t = scene.t;
  const double zoom = 0.6 * std::max(1.0 - t, 0.0) + 16.2 * std::min(t, 1.0);
  const double angle = -static_cast<double>(scene.hull.angle);
  const double c = std::cos(angle), s = std::sin(angle);
  const double cx = scene.hull.position.x, cy = scene.hull.position.y;
  Affine2 m;
  m.xx = zoom * c;
  m.xy = -zoom * s;
  m.tx = 500.0 - zoom * (c * cx - s * cy);
  m.yx = -zoom * s;
  m.yy = -zoom * c;
  m.ty = 600.0 + zoom * (s * cx + c * cy);
  return m;
}

// True if the four corners of the surface map inside the playfield square,
// i.e. the bg polygon would cover the whole frame.
bool PlayfieldCoversSurface(const Affine2& world_to_surface) {
  const Affine2& m = world_to_surface;
  const double det = m.xx * m.yy - m.xy * m.yx;
  for (double X : {0.0, kSurfaceW}) {
    for (double Y : {0.0, kSurfaceH}) {
      const double u = X - m.tx, v = Y - m.ty;
      const double wx = (m.yy * u - m.xy * v) / det;
      const double wy = (-m.yx * u + m.xx * v) / det;
      if (std::abs(wx) > kPlayfield || std::abs(wy) > kPlayfield) return false;
    }
  }
  return true;
}

void FillRect(Canvas* canvas, double x0, double y0, double x1, double y1,
              Rgb color) {
  const Vec2 pts[4] = {{static_cast<float>(x0), static_cast<float>(y0)},
                       {static_cast<float>(x1), static_cast<float>(y0)},
                       {static_cast<float>(x1), static_cast<float>(y1)},
                       {static_cast<float>(x0), static_cast<float>(y1)}};
  canvas->FillPolygon(pts, 4, color);
}

// Skid trails as 2-px wide segments of the surface (pygame.draw.lines).
void DrawSkids(const std::vector<SkidTrail>& skids, const Affine2& to_surface,
               Canvas* canvas) {
  for (const SkidTrail& trail : skids) {
    const Rgb color = trail.grass ? kMudColor : kBlack;
    for (size_t i = 1; i < trail.points.size(); ++i) {
      const Vec2 a = to_surface.Apply(trail.points[i - 1]);
      const Vec2 b = to_surface.Apply(trail.points[i]);
      const float dx = b.x - a.x, dy = b.y - a.y;
      const float len = std::sqrt(dx * dx + dy * dy);
      if (len <= 0) continue;
      const float nx = -dy / len, ny = dx / len;  // half-width 1 px
      const Vec2 quad[4] = {{a.x + nx, a.y + ny},
                            {b.x + nx, b.y + ny},
                            {b.x - nx, b.y - ny},
                            {a.x - nx, a.y - ny}};
      canvas->FillPolygon(quad, 4, color);
    }
  }
}

void DrawWheel(const WheelView& wheel, const Affine2& world_to_px,
               Canvas* canvas) {
  canvas->SetTransform(Compose(world_to_px, PoseTransform(wheel.pose)));
  const float w = kWheelHalfWidth, r = kWheelRadius;
  const Vec2 box[4] = {{-w, r}, {w, r}, {w, -r}, {-w, -r}};
  canvas->FillPolygon(box, 4, kWheelColor);
  // Tread stripe (car_racing.md 6.1 step 5).
  const double a1 = wheel.phase, a2 = wheel.phase + 1.2;
  const double s1 = std::sin(a1), s2 = std::sin(a2);
  if (s1 > 0 && s2 > 0) return;
  double c1 = std::cos(a1), c2 = std::cos(a2);
  if (s1 > 0) c1 = (c1 > 0) - (c1 < 0);
  if (s2 > 0) c2 = (c2 > 0) - (c2 < 0);
  const float y1 = static_cast<float>(r * c1), y2 = static_cast<float>(r * c2);
  const Vec2 stripe[4] = {{-w, y1}, {w, y1}, {w, y2}, {-w, y2}};
  canvas->FillPolygon(stripe, 4, kTreadColor);
}

void VerticalIndicator(Canvas* canvas, int place, double val, Rgb color) {
  const double x0 = place * kIndicatorS, x1 = (place + 1) * kIndicatorS;
  FillRect(canvas, x0, kSurfaceH - (kIndicatorH + kIndicatorH * val), x1,
           kSurfaceH - kIndicatorH, color);
}

void HorizontalIndicator(Canvas* canvas, int place, double val, Rgb color) {
  const double x0 = place * kIndicatorS, x1 = (place + val) * kIndicatorS;
  FillRect(canvas, x0, kSurfaceH - 4 * kIndicatorH, x1,
           kSurfaceH - 2 * kIndicatorH, color);
}

// 7-segment digits sized like freesansbold at 42 px: 23.4 px advance,
// 30 px tall, centred on (60, 750) of the surface (car_racing.md 6.4).
void DrawScore(Canvas* canvas, double total_reward) {
  constexpr double kAdvance = 23.4, kGlyphW = 18, kGlyphH = 30, kStroke = 5;
  constexpr double kCentreX = 60, kCentreY = 750;
  // Segment bits: a b c d e f g (top, top-right, bottom-right, bottom,
  // bottom-left, top-left, middle).
  static constexpr std::array<uint8_t, 10> kDigits = {
      0x3F, 0x06, 0x5B, 0x4F, 0x66, 0x6D, 0x7D, 0x07, 0x7F, 0x6F};
  constexpr uint8_t kMinus = 0x40;
  // "%04i" truncates toward zero; clamp so the cast is defined.
  const double clamped = std::clamp(std::trunc(total_reward), -1e9, 1e9);
  char text[16];
  std::snprintf(text, sizeof(text), "%04d", static_cast<int>(clamped));
  const int n = static_cast<int>(std::char_traits<char>::length(text));
  const double left = kCentreX - n * kAdvance / 2;
  const double y0 = kCentreY - kGlyphH / 2, y1 = kCentreY + kGlyphH / 2;
  const double ym = kCentreY;
  for (int k = 0; k < n; ++k) {
    const uint8_t bits = text[k] == '-' ? kMinus : kDigits[text[k] - '0'];
    const double x0 = left + k * kAdvance + (kAdvance - kGlyphW) / 2;
    const double x1 = x0 + kGlyphW;
    const double h = kStroke / 2;
    if (bits & 0x01) FillRect(canvas, x0, y0, x1, y0 + kStroke, kWhite);
    if (bits & 0x02) FillRect(canvas, x1 - kStroke, y0, x1, ym + h, kWhite);
    if (bits & 0x04) FillRect(canvas, x1 - kStroke, ym - h, x1, y1, kWhite);
    if (bits & 0x08) FillRect(canvas, x0, y1 - kStroke, x1, y1, kWhite);
    if (bits & 0x10) FillRect(canvas, x0, ym - h, x0 + kStroke, y1, kWhite);
    if (bits & 0x20) FillRect(canvas, x0, y0, x0 + kStroke, ym + h, kWhite);
    if (bits & 0x40) FillRect(canvas, x0, ym - h, x1, ym + h, kWhite);
  }
}

// Gymnasium's _render in draw order (car_racing.md 6.1): playfield, grass,
// road, [skids], wheels + treads, hull, then the indicator bar and score.
void DrawFrame(const Scene& scene, bool draw_skids, Canvas* canvas) {
  const Affine2 surface_to_px = {canvas->width() / kSurfaceW,  0, 0, 0,
                                 canvas->height() / kSurfaceH, 0};
  const Affine2 world_to_surface = WorldToSurface(scene);
  const Affine2 world_to_px = Compose(surface_to_px, world_to_surface);

  // Where the playfield fills the frame, clearing to bg replaces its
  // full-frame polygon (same pixels, less fill work).
  const bool covered = PlayfieldCoversSurface(world_to_surface);
  canvas->Clear(covered ? scene.bg_color : kBlack);
  canvas->SetTransform(world_to_px);
  if (!covered) {
    FillRect(canvas, -kPlayfield, -kPlayfield, kPlayfield, kPlayfield,
             scene.bg_color);
  }
  for (int x = -20; x < 20; x += 2) {
    for (int y = -20; y < 20; y += 2) {
      FillRect(canvas, kGrassDim * x, kGrassDim * y, kGrassDim * (x + 1),
               kGrassDim * (y + 1), scene.grass_color);
    }
  }
  if (scene.road != nullptr) {
    for (const RoadQuad& quad : *scene.road) {
      canvas->FillPolygon(quad.pts.data(), 4, quad.color);
    }
  }
  if (draw_skids && scene.skids != nullptr) {
    canvas->SetTransform(surface_to_px);
    DrawSkids(*scene.skids, world_to_surface, canvas);
  }
  for (const WheelView& wheel : scene.wheels) {
    DrawWheel(wheel, world_to_px, canvas);
  }
  canvas->SetTransform(Compose(world_to_px, PoseTransform(scene.hull)));
  for (const std::vector<Vec2>& poly : HullPolygons()) {
    canvas->FillPolygon(poly.data(), static_cast<int>(poly.size()), kHullColor);
  }

  // Indicator bar (car_racing.md 6.3), drawn only where |raw value| > 1e-4.
  canvas->SetTransform(surface_to_px);
  FillRect(canvas, 0, kSurfaceH - 5 * kIndicatorH, kSurfaceW, kSurfaceH,
           kBlack);
  const double speed = std::hypot(scene.hull_velocity.x, scene.hull_velocity.y);
  constexpr double kMin = 1e-4;
  if (speed > kMin) VerticalIndicator(canvas, 5, 0.02 * speed, kWhite);
  for (int i = 0; i < 4; ++i) {
    const double omega = scene.wheels[i].omega;
    const Rgb color = i < 2 ? Rgb{0, 0, 255} : Rgb{51, 0, 255};
    if (std::abs(omega) > kMin) {
      VerticalIndicator(canvas, 7 + i, 0.01 * omega, color);
    }
  }
  const double steer = scene.wheels[0].joint_angle;
  if (std::abs(steer) > kMin) {
    HorizontalIndicator(canvas, 20, -10.0 * steer, Rgb{0, 255, 0});
  }
  const double gyro = scene.hull_angular_velocity;
  if (std::abs(gyro) > kMin) {
    HorizontalIndicator(canvas, 30, -0.8 * gyro, Rgb{255, 0, 0});
  }
  DrawScore(canvas, scene.total_reward);
}

class CanvasSceneRenderer : public SceneRenderer {
 public:
  CanvasSceneRenderer(const RenderOptions& options,
                      std::unique_ptr<Canvas> state)
      : options_(options), state_(std::move(state)) {
    if (options_.smoothscale_offset) {
      state_->SetOutputLut(
          SmoothscaleFlatLut(1000, 800, kStateWidth, kStateHeight));
    }
  }

  void RenderState(const Scene& scene, uint8_t* out) override {
    DrawFrame(scene, /*draw_skids=*/false, state_.get());
    state_->ReadRgb(out);
  }

  Status RenderHuman(const Scene& scene, uint8_t* out) override {
    if (human_ == nullptr) {
      XG_ASSIGN_OR_RETURN(
          human_, CreateCanvas({options_.human_backend, kHumanWidth,
                                kHumanHeight, options_.human_supersample}));
      if (options_.smoothscale_offset) {
        human_->SetOutputLut(
            SmoothscaleFlatLut(1000, 800, kHumanWidth, kHumanHeight));
      }
    }
    DrawFrame(scene, /*draw_skids=*/true, human_.get());
    human_->ReadRgb(out);
    return Status::Ok();
  }

 private:
  RenderOptions options_;
  std::unique_ptr<Canvas> state_;
  std::unique_ptr<Canvas> human_;  // created by the first RenderHuman
};

}  // namespace

void DrawSceneOnCanvas(const Scene& scene, bool draw_skids, Canvas* canvas) {
  DrawFrame(scene, draw_skids, canvas);
}

StatusOr<std::unique_ptr<SceneRenderer>> SceneRenderer::Create(
    const RenderOptions& options) {
  if (!IsCanvasBackend(options.human_backend)) {
    return InvalidArgumentError("unknown canvas backend '" +
                                options.human_backend +
                                "' (known: " + KnownCanvasBackends() + ")");
  }
  CanvasOptions state{options.state_backend, kStateWidth, kStateHeight,
                      options.state_supersample};
  XG_ASSIGN_OR_RETURN(std::unique_ptr<Canvas> state_canvas,
                      CreateCanvas(state));
  return std::unique_ptr<SceneRenderer>(
      new CanvasSceneRenderer(options, std::move(state_canvas)));
}

}  // namespace xgdrl::env
