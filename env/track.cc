#include "env/track.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "env/numpy_rng.h"

namespace xgdrl::env {
namespace {

constexpr double kPi = 3.14159265358979323846;  // == math.pi
constexpr int kMaxAttempts = 100;

int Wrap(int i, int n) { return ((i % n) + n) % n; }

double Sign(double v) { return v > 0 ? 1.0 : (v < 0 ? -1.0 : 0.0); }

// One _create_track attempt (3.1 - 3.4): the closed loop's points, or
// nullopt on failure. Consumes 24 draws from rng either way.
std::optional<std::vector<TrackPoint>> TraceLoop(NumpyGenerator& rng) {
  struct Checkpoint {
    double alpha, x, y;
  };
  std::array<Checkpoint, kCheckpoints> checkpoints;
  double start_alpha = 0;
  for (int c = 0; c < kCheckpoints; ++c) {
    const double noise = rng.Uniform(0, 2 * kPi * 1 / kCheckpoints);
    double alpha = 2 * kPi * c / kCheckpoints + noise;
    double rad = rng.Uniform(kTrackRad / 3, kTrackRad);
    if (c == 0) {
      alpha = 0;
      rad = 1.5 * kTrackRad;
    }
    if (c == kCheckpoints - 1) {
      alpha = 2 * kPi * c / kCheckpoints;
      start_alpha = 2 * kPi * (-0.5) / kCheckpoints;
      rad = 1.5 * kTrackRad;
    }
    checkpoints[c] = {alpha, rad * std::cos(alpha), rad * std::sin(alpha)};
  }

  double x = 1.5 * kTrackRad, y = 0, beta = 0;
  int dest_i = 0;
  int laps = 0;
  int no_freeze = 2500;
  bool visited_other_side = false;
  std::vector<TrackPoint> track;
  track.reserve(no_freeze);
  while (true) {
    double alpha = std::atan2(y, x);
    if (visited_other_side && alpha > 0) {
      laps += 1;
      visited_other_side = false;
    }
    if (alpha < 0) {
      visited_other_side = true;
      alpha += 2 * kPi;
    }
    double dest_x = 0, dest_y = 0;
    while (true) {
      bool failed = true;
      while (true) {
        const Checkpoint& cp = checkpoints[dest_i % kCheckpoints];
        dest_x = cp.x;
        dest_y = cp.y;
        if (alpha <= cp.alpha) {
          failed = false;
          break;
        }
        dest_i += 1;
        if (dest_i % kCheckpoints == 0) break;
      }
      if (!failed) break;
      alpha -= 2 * kPi;
    }
    const double r1x = std::cos(beta);
    const double r1y = std::sin(beta);
    const double p1x = -r1y;
    const double p1y = r1x;
    double proj = r1x * (dest_x - x) + r1y * (dest_y - y);
    while (beta - alpha > 1.5 * kPi) beta -= 2 * kPi;
    while (beta - alpha < -1.5 * kPi) beta += 2 * kPi;
    const double prev_beta = beta;
    proj *= kScale;
    if (proj > 0.3) beta -= std::min(kTrackTurnRate, std::abs(0.001 * proj));
    if (proj < -0.3) beta += std::min(kTrackTurnRate, std::abs(0.001 * proj));
    x += p1x * kTrackDetailStep;
    y += p1y * kTrackDetailStep;
    track.push_back({alpha, prev_beta * 0.5 + beta * 0.5, x, y});
    if (laps > 4) break;
    no_freeze -= 1;
    if (no_freeze == 0) break;
  }

  // 3.3: the last two passes through the start line bound one clean lap.
  int i1 = -1, i2 = -1;
  int i = static_cast<int>(track.size());
  while (true) {
    i -= 1;
    if (i == 0) return std::nullopt;
    const bool pass =
        track[i].alpha > start_alpha && track[i - 1].alpha <= start_alpha;
    if (pass && i2 == -1) {
      i2 = i;
    } else if (pass && i1 == -1) {
      i1 = i;
      break;
    }
  }
  std::vector<TrackPoint> loop(track.begin() + i1, track.begin() + (i2 - 1));
  if (loop.empty()) return std::nullopt;

  // 3.4: Gymnasium's per-component "perpendicular jump", copied as is.
  const double b0 = loop.front().beta;
  const double gx = std::cos(b0) * (loop.front().x - loop.back().x);
  const double gy = std::sin(b0) * (loop.front().y - loop.back().y);
  if (std::sqrt(gx * gx + gy * gy) > kTrackDetailStep) return std::nullopt;
  return loop;
}

std::vector<bool> CurbFlags(const std::vector<TrackPoint>& t) {
  const int n = static_cast<int>(t.size());
  std::vector<bool> border(n, false);
  for (int i = 0; i < n; ++i) {
    bool good = true;
    double oneside = 0;
    for (int neg = 0; neg < kBorderMinCount; ++neg) {
      const double d = t[Wrap(i - neg, n)].beta - t[Wrap(i - neg - 1, n)].beta;
      good = good && std::abs(d) > kTrackTurnRate * 0.2;
      oneside += Sign(d);
    }
    border[i] = good && std::abs(oneside) == kBorderMinCount;
  }
  // In place and ascending, as Gymnasium: wrapped writes for i < 3 reach
  // indices that are visited later and propagate again.
  for (int i = 0; i < n; ++i) {
    for (int neg = 0; neg < kBorderMinCount; ++neg) {
      const int j = Wrap(i - neg, n);
      border[j] = border[j] || border[i];
    }
  }
  return border;
}

std::vector<TileGeometry> TileQuads(const std::vector<TrackPoint>& t,
                                    const std::vector<bool>& border) {
  const int n = static_cast<int>(t.size());
  std::vector<TileGeometry> tiles(n);
  const double w = kTrackWidth;
  for (int i = 0; i < n; ++i) {
    const TrackPoint& p1 = t[i];
    const TrackPoint& p2 = t[Wrap(i - 1, n)];
    const double c1 = std::cos(p1.beta), s1 = std::sin(p1.beta);
    const double c2 = std::cos(p2.beta), s2 = std::sin(p2.beta);
    TileGeometry& g = tiles[i];
    g.quad = {{{p1.x - w * c1, p1.y - w * s1},
               {p1.x + w * c1, p1.y + w * s1},
               {p2.x + w * c2, p2.y + w * s2},
               {p2.x - w * c2, p2.y - w * s2}}};
    if (border[i]) {
      const double side = Sign(p2.beta - p1.beta);
      const double wb = w + kBorder;
      g.has_curb = true;
      g.curb = {{{p1.x + side * w * c1, p1.y + side * w * s1},
                 {p1.x + side * wb * c1, p1.y + side * wb * s1},
                 {p2.x + side * wb * c2, p2.y + side * wb * s2},
                 {p2.x + side * w * c2, p2.y + side * w * s2}}};
    }
  }
  return tiles;
}

RoadQuad ToRoadQuad(const std::array<std::array<double, 2>, 4>& q, Rgb color) {
  RoadQuad r;
  for (int k = 0; k < 4; ++k) {
    r.pts[k] = {static_cast<float>(q[k][0]), static_cast<float>(q[k][1])};
  }
  r.color = color;
  return r;
}

Track Finish(std::vector<TrackPoint> points, std::optional<uint64_t> seed,
             int attempts) {
  Track t;
  t.seed = seed;
  t.attempts = attempts;
  t.points = std::move(points);
  t.border = CurbFlags(t.points);
  t.tiles = TileQuads(t.points, t.border);
  return t;
}

}  // namespace

int Track::num_curbs() const {
  int n = 0;
  for (bool b : border) n += b ? 1 : 0;
  return n;
}

std::vector<RoadQuad> Track::RoadQuads(std::vector<int>* tile_to_quad) const {
  std::vector<RoadQuad> quads;
  quads.reserve(tiles.size() + num_curbs());
  if (tile_to_quad != nullptr) tile_to_quad->assign(tiles.size(), -1);
  for (size_t i = 0; i < tiles.size(); ++i) {
    // road_color + 0.01 * (i % 3) * 255, drawn with int(): 102, 104, 107.
    const int shade = static_cast<int>(0.01 * (i % 3) * 255);
    const Rgb tile_color{static_cast<uint8_t>(kRoadColor.r + shade),
                         static_cast<uint8_t>(kRoadColor.g + shade),
                         static_cast<uint8_t>(kRoadColor.b + shade)};
    if (tile_to_quad != nullptr) (*tile_to_quad)[i] = quads.size();
    quads.push_back(ToRoadQuad(tiles[i].quad, tile_color));
    if (tiles[i].has_curb) {
      const Rgb curb_color = i % 2 == 0 ? Rgb{255, 255, 255} : Rgb{255, 0, 0};
      quads.push_back(ToRoadQuad(tiles[i].curb, curb_color));
    }
  }
  return quads;
}

StatusOr<Track> GenerateTrack(uint64_t seed) {
  NumpyGenerator rng(seed);
  for (int attempt = 1; attempt <= kMaxAttempts; ++attempt) {
    std::optional<std::vector<TrackPoint>> loop = TraceLoop(rng);
    if (loop.has_value()) return Finish(std::move(*loop), seed, attempt);
  }
  return InternalError("track generation failed " +
                       std::to_string(kMaxAttempts) + " times for seed " +
                       std::to_string(seed));
}

StatusOr<Track> TrackFromPoints(std::vector<TrackPoint> points,
                                std::optional<uint64_t> seed) {
  const int n = static_cast<int>(points.size());
  if (n < 8) {
    return InvalidArgumentError("a track needs at least 8 points, got " +
                                std::to_string(n));
  }
  for (int i = 0; i < n; ++i) {
    const TrackPoint& p = points[i];
    if (!std::isfinite(p.alpha) || !std::isfinite(p.beta) ||
        !std::isfinite(p.x) || !std::isfinite(p.y)) {
      return InvalidArgumentError("track point " + std::to_string(i) +
                                  " has a non-finite value");
    }
  }
  for (int i = 0; i < n; ++i) {
    const TrackPoint& a = points[i];
    const TrackPoint& b = points[Wrap(i - 1, n)];
    const double d = std::hypot(a.x - b.x, a.y - b.y);
    if (d > 4 * kTrackDetailStep) {
      return InvalidArgumentError(
          "track points " + std::to_string(Wrap(i - 1, n)) + " and " +
          std::to_string(i) + " are " + std::to_string(d) +
          " units apart; the track is not a closed chain of tiles");
    }
  }
  return Finish(std::move(points), seed, 1);
}

}  // namespace xgdrl::env
