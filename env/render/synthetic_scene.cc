#include "env/render/synthetic_scene.h"

#include <cmath>

#include "env/car_geometry.h"

namespace xgdrl::env {
namespace {

constexpr double kStep = 3.5;
constexpr double kHalfWidth = 40.0 / 6.0;
constexpr double kBorder = 8.0 / 6.0;

Vec2 Offset(double x, double y, double beta, double d) {
  return {static_cast<float>(x + d * std::cos(beta)),
          static_cast<float>(y + d * std::sin(beta))};
}

}  // namespace

SyntheticRoad MakeRoad(Vec2 start, double beta0,
                       const std::vector<double>& turn) {
  SyntheticRoad out;
  std::vector<RoadQuad>& road = out.quads;
  double x = start.x, y = start.y, beta = beta0;
  for (size_t i = 0; i < turn.size(); ++i) {
    const double x2 = x, y2 = y, beta2 = beta;
    x += kStep * -std::sin(beta);
    y += kStep * std::cos(beta);
    beta += turn[i];
    RoadQuad tile;
    tile.pts = {Offset(x, y, beta, -kHalfWidth), Offset(x, y, beta, kHalfWidth),
                Offset(x2, y2, beta2, kHalfWidth),
                Offset(x2, y2, beta2, -kHalfWidth)};
    const uint8_t shade = static_cast<uint8_t>(0.01 * (i % 3) * 255);
    tile.color = {static_cast<uint8_t>(kRoadColor.r + shade),
                  static_cast<uint8_t>(kRoadColor.g + shade),
                  static_cast<uint8_t>(kRoadColor.b + shade)};
    road.push_back(tile);
    // Heading (-sin a, cos a) along p2 -> p1.
    out.centre.push_back(
        {{static_cast<float>((x + x2) / 2), static_cast<float>((y + y2) / 2)},
         static_cast<float>(std::atan2(-(x - x2), y - y2))});
    if (std::abs(turn[i]) > 0.062) {
      // side = sign(beta2 - beta1): the outside of the bend.
      const double side = turn[i] > 0 ? -1.0 : 1.0;
      RoadQuad curb;
      curb.pts = {Offset(x, y, beta, side * kHalfWidth),
                  Offset(x, y, beta, side * (kHalfWidth + kBorder)),
                  Offset(x2, y2, beta2, side * (kHalfWidth + kBorder)),
                  Offset(x2, y2, beta2, side * kHalfWidth)};
      curb.color = i % 2 == 0 ? Rgb{255, 255, 255} : Rgb{255, 0, 0};
      road.push_back(curb);
    }
  }
  return out;
}

SyntheticRoad MakeLoopRoad(double x0, int straight_tiles) {
  std::vector<double> turn;
  const double quarter = M_PI / 2 / 10;
  for (int side = 0; side < 4; ++side) {
    turn.insert(turn.end(), straight_tiles, 0.0);
    turn.insert(turn.end(), 10, quarter);
  }
  return MakeRoad({static_cast<float>(x0), 0}, 0.0, turn);
}

Scene MakeCarScene(const std::vector<RoadQuad>* road, Pose hull, double t,
                   float steer) {
  Scene scene;
  scene.road = road;
  scene.hull = hull;
  scene.t = t;
  const float c = std::cos(hull.angle), s = std::sin(hull.angle);
  for (int i = 0; i < 4; ++i) {
    const Vec2 a = kWheelAnchors[i];
    WheelView& w = scene.wheels[i];
    w.pose.position = {hull.position.x + c * a.x - s * a.y,
                       hull.position.y + s * a.x + c * a.y};
    w.joint_angle = i < 2 ? steer : 0.0f;
    w.pose.angle = hull.angle + w.joint_angle;
  }
  return scene;
}

}  // namespace xgdrl::env
