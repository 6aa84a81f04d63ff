// The car's shape (car_racing.md 4.1): shared by the physics, which builds
// fixtures from it, and the renderer, which draws it. World units, car frame
// (+y forward, +x right).
#ifndef XGDRL_ENV_CAR_GEOMETRY_H_
#define XGDRL_ENV_CAR_GEOMETRY_H_

#include <array>
#include <vector>

#include "env/scene.h"

namespace xgdrl::env {

inline constexpr float kCarSize = 0.02f;  // polygon units -> world units

// Hull fixtures: front wing, nose, body octagon, rear wing (draw order).
inline const std::array<std::vector<Vec2>, 4>& HullPolygons() {
  static const std::array<std::vector<Vec2>, 4> polys = {{
      {{-1.2f, 2.6f}, {1.2f, 2.6f}, {1.2f, 2.2f}, {-1.2f, 2.2f}},
      {{-0.3f, 2.4f}, {0.3f, 2.4f}, {0.4f, 0.4f}, {-0.4f, 0.4f}},
      {{0.5f, 0.4f},
       {1.0f, -0.2f},
       {1.0f, -0.8f},
       {0.4f, -1.8f},
       {-0.4f, -1.8f},
       {-1.0f, -0.8f},
       {-1.0f, -0.2f},
       {-0.5f, 0.4f}},
      {{-1.0f, -2.4f}, {1.0f, -2.4f}, {1.0f, -1.8f}, {-1.0f, -1.8f}},
  }};
  return polys;
}

inline constexpr float kWheelRadius = 0.54f;     // half-length along +y
inline constexpr float kWheelHalfWidth = 0.28f;  // half-width along +x

// Wheel anchors on the hull: 0 front-left, 1 front-right, 2 rear-left,
// 3 rear-right.
inline constexpr std::array<Vec2, 4> kWheelAnchors = {
    {{-1.1f, 1.6f}, {1.1f, 1.6f}, {-1.1f, -1.64f}, {1.1f, -1.64f}}};

}  // namespace xgdrl::env

#endif  // XGDRL_ENV_CAR_GEOMETRY_H_
