// Scene: the plain-data picture of a CarRacing state that the physics hands
// to a renderer. No Box2D, no drawing types: physics fills it, render/ reads
// it. World units (1 unit = SCALE=6 pixels of the original 1000x800 surface
// at zoom 1), world frame y-up, angles in radians counter-clockwise.
#ifndef XGDRL_ENV_SCENE_H_
#define XGDRL_ENV_SCENE_H_

#include <array>
#include <cstdint>
#include <vector>

namespace xgdrl::env {

struct Vec2 {
  float x = 0;
  float y = 0;
};

struct Rgb {
  uint8_t r = 0;
  uint8_t g = 0;
  uint8_t b = 0;
  bool operator==(const Rgb& o) const { return r == o.r && g == o.g && b == o.b; }
};

// Default colours of CarRacing-v3 (car_racing.md 2, 3.6, 6.1).
inline constexpr Rgb kRoadColor{102, 102, 102};
inline constexpr Rgb kBgColor{102, 204, 102};
inline constexpr Rgb kGrassColor{102, 230, 102};
inline constexpr Rgb kHullColor{204, 0, 0};
inline constexpr Rgb kWheelColor{0, 0, 0};
inline constexpr Rgb kTreadColor{77, 77, 77};

// One road quad (a tile or a curb), world coordinates, in draw order.
struct RoadQuad {
  std::array<Vec2, 4> pts;
  Rgb color;
};

// A rigid body's pose in the world.
struct Pose {
  Vec2 position;
  float angle = 0;  // radians, CCW
};

struct WheelView {
  Pose pose;
  float phase = 0;        // radians, drawing only (tread stripe)
  float omega = 0;        // rad/s, ABS indicator
  float joint_angle = 0;  // steering joint angle, radians (wheel 0 is shown)
};

// Skid trail (human view only): a polyline in world coordinates.
struct SkidTrail {
  std::vector<Vec2> points;
  bool grass = false;  // mud colour (102,102,0) on grass, black on road
};

struct Scene {
  // Road polygons in draw order (tile i, then curb i if any). Owned by the
  // simulator; valid until its next Reset. Visited tiles are recoloured to
  // road_color as in Gymnasium >= 0.26.1.
  const std::vector<RoadQuad>* road = nullptr;
  Rgb road_color = kRoadColor;
  Rgb bg_color = kBgColor;
  Rgb grass_color = kGrassColor;

  Pose hull;
  Vec2 hull_velocity;           // units/s, world frame
  float hull_angular_velocity = 0;  // rad/s
  std::array<WheelView, 4> wheels;  // 0 FL, 1 FR, 2 RL, 3 RR

  const std::vector<SkidTrail>* skids = nullptr;  // may be null

  double t = 0;           // seconds since reset (drives the zoom-in)
  double total_reward = 0;  // the running score printed in the bar
};

}  // namespace xgdrl::env

#endif  // XGDRL_ENV_SCENE_H_
