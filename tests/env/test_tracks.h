// Small synthetic tracks for tests.
#ifndef XGDRL_TESTS_ENV_TEST_TRACKS_H_
#define XGDRL_TESTS_ENV_TEST_TRACKS_H_

#include <cmath>
#include <memory>
#include <vector>

#include "common/check.h"
#include "env/track.h"

namespace xgdrl::env {

// A circle of radius 40 centred at (cx, 0); the car starts at (cx + 40, 0).
inline std::shared_ptr<const Track> CircleTrack(double cx) {
  std::vector<TrackPoint> pts;
  const int n = 72;
  for (int i = 0; i < n; ++i) {
    const double th = 2 * M_PI * i / n;
    pts.push_back({th, th, cx + 40 * std::cos(th), 40 * std::sin(th)});
  }
  StatusOr<Track> t = TrackFromPoints(pts, std::nullopt);
  XG_CHECK(t.ok()) << t.status();
  return std::make_shared<const Track>(std::move(t).value());
}

}  // namespace xgdrl::env

#endif  // XGDRL_TESTS_ENV_TEST_TRACKS_H_
