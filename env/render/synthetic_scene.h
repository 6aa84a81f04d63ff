// Hand-built Scenes for renderer tests and benchmarks: roads of tiles laid
// out like the simulator's (car_racing.md 3.6) and a car at a chosen pose,
// without running any physics.
#ifndef XGDRL_ENV_RENDER_SYNTHETIC_SCENE_H_
#define XGDRL_ENV_RENDER_SYNTHETIC_SCENE_H_

#include <vector>

#include "env/scene.h"

namespace xgdrl::env {

// A road that starts at `start` heading along `beta0` (heading vector
// (-sin beta, cos beta), so beta0 = 0 points along +y) and turns by
// turn[i] radians at tile i. Each step is 3.5 units; tiles are 13.33 wide
// with colours road + 0, 2, 5 by i % 3; a curb (white even / red odd, on the
// outer side) follows every tile whose turn exceeds 0.062 rad in magnitude.
// Draw order: tile i, then its curb.
struct SyntheticRoad {
  std::vector<RoadQuad> quads;  // draw order
  std::vector<Pose> centre;     // per tile: its midpoint, heading along it
};
SyntheticRoad MakeRoad(Vec2 start, double beta0,
                       const std::vector<double>& turn);

// A closed loop around the origin: four straights of `straight_tiles` and
// four left quarter turns of 10 tiles (with curbs). Starts at (x0, 0)
// heading +y.
SyntheticRoad MakeLoopRoad(double x0, int straight_tiles);

// A scene with the car at `hull` (wheels at their anchors, front wheels
// steered by `steer` rad), at time t after reset; other fields default.
Scene MakeCarScene(const std::vector<RoadQuad>* road, Pose hull, double t,
                   float steer = 0);

}  // namespace xgdrl::env

#endif  // XGDRL_ENV_RENDER_SYNTHETIC_SCENE_H_
