// A pure-pursuit driver for tests: steers toward a track point a few tiles
// ahead and holds a target speed. Deterministic; no learning.
#ifndef XGDRL_TESTS_ENV_PURE_PURSUIT_H_
#define XGDRL_TESTS_ENV_PURE_PURSUIT_H_

#include <algorithm>
#include <cmath>

#include "env/action.h"
#include "env/track.h"

namespace xgdrl::env {

class PurePursuit {
 public:
  // lookahead: tiles ahead of the nearest one it aims at, beyond a
  // speed-dependent 3 + speed / 20; a large one cuts the corners.
  explicit PurePursuit(const Track& track, double target_speed = 90,
                       int lookahead = 0)
      : track_(track), target_speed_(target_speed), lookahead_(lookahead) {}

  // x, y: hull position; angle: hull angle (rad); speed: units/s.
  Action Act(double x, double y, double angle, double speed) {
    const int n = track_.num_tiles();
    // Follow the nearest point forward from the last one (no wrap jumps).
    double best = 1e18;
    int best_i = nearest_;
    for (int k = -3; k < 30; ++k) {
      const int i = ((nearest_ + k) % n + n) % n;
      const double d =
          std::hypot(track_.points[i].x - x, track_.points[i].y - y);
      if (d < best) {
        best = d;
        best_i = i;
      }
    }
    if (best > 2 * kTrackWidth) {  // lost: search the whole track
      for (int i = 0; i < n; ++i) {
        const double d =
            std::hypot(track_.points[i].x - x, track_.points[i].y - y);
        if (d < best) {
          best = d;
          best_i = i;
        }
      }
    }
    nearest_ = best_i;
    const int ahead = 3 + lookahead_ + static_cast<int>(speed / 20);
    const TrackPoint& target = track_.points[(nearest_ + ahead) % n];
    // Car forward is +y of the car frame: (-sin a, cos a).
    const double heading = angle + M_PI / 2;
    double err = std::atan2(target.y - y, target.x - x) - heading;
    err = std::remainder(err, 2 * M_PI);  // > 0: target on the left
    Action a;
    a.steer = static_cast<float>(std::clamp(-1.5 * err, -1.0, 1.0));
    // Slow down when the road ahead bends.
    const TrackPoint& far = track_.points[(nearest_ + 12) % n];
    const double bend = std::abs(
        std::remainder(far.beta - track_.points[nearest_].beta, 2 * M_PI));
    const double want = target_speed_ * std::max(0.45, 1.0 - 0.6 * bend);
    // Full gas while steering hard spins the rear-driven car.
    a.gas = speed < want ? (std::abs(a.steer) > 0.5f ? 0.2f : 1.0f) : 0.0f;
    a.brake = speed > want + 8 ? 0.3f : 0.0f;
    return a;
  }

 private:
  const Track& track_;
  double target_speed_;
  int lookahead_;
  int nearest_ = 0;
};

}  // namespace xgdrl::env

#endif  // XGDRL_TESTS_ENV_PURE_PURSUIT_H_
