// CarRacing-v3 track: generation from a seed (car_racing.md 3), the derived
// curb flags and road quads, and construction from imported points.
//
//   XG_ASSIGN_OR_RETURN(Track t, GenerateTrack(/*seed=*/0));
//   t.points.size();   // 319 tiles, as Gymnasium's reset(seed=0)
//
// Generation is double precision and seed-exact with Gymnasium >= 1.0 (the
// same numpy PCG64 stream, the same retry loop), so tracks can be compared
// with and exchanged with the Python original. A Track is an immutable value
// once built; it is safe to share between threads read-only.
#ifndef XGDRL_ENV_TRACK_H_
#define XGDRL_ENV_TRACK_H_

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include "common/status.h"
#include "env/scene.h"

namespace xgdrl::env {

// Section 1 constants (world units unless stated).
inline constexpr double kScale = 6.0;
inline constexpr double kTrackRad = 900.0 / kScale;        // 150
inline constexpr double kPlayfield = 2000.0 / kScale;      // 333.33
inline constexpr double kTrackDetailStep = 21.0 / kScale;  // 3.5, tile length
inline constexpr double kTrackTurnRate = 0.31;             // rad
inline constexpr double kTrackWidth = 40.0 / kScale;       // half-width
inline constexpr double kBorder = 8.0 / kScale;            // curb width
inline constexpr int kBorderMinCount = 4;
inline constexpr int kCheckpoints = 12;

// One track point (Gymnasium's self.track entry): alpha = polar angle used
// for the checkpoint search (rad), beta = road heading normal (rad; the road
// runs along (-sin beta, cos beta)), x, y = centre line position.
struct TrackPoint {
  double alpha = 0;
  double beta = 0;
  double x = 0;
  double y = 0;
};

// A road tile quad (car_racing.md 3.6) in world coordinates, and the curb
// beside it when the tile is on a hard turn.
struct TileGeometry {
  std::array<std::array<double, 2>, 4> quad;
  bool has_curb = false;
  std::array<std::array<double, 2>, 4> curb;
};

struct Track {
  // The seed it was generated from, if any (imported tracks may have none).
  std::optional<uint64_t> seed;
  // Number of _create_track attempts the seed needed (1 for imports).
  int attempts = 1;
  std::vector<TrackPoint> points;   // one per tile, N = points.size()
  std::vector<bool> border;         // curb flags (3.5), size N
  std::vector<TileGeometry> tiles;  // size N

  int num_tiles() const { return static_cast<int>(points.size()); }
  int num_curbs() const;

  // Road polygons in Gymnasium's draw order (tile i, then curb i), with the
  // default colours: tiles road + int(2.55 * (i % 3)), curbs white on even i,
  // red on odd i. tile_to_quad[i] is the index of tile i in the result.
  std::vector<RoadQuad> RoadQuads(std::vector<int>* tile_to_quad) const;
};

// Gymnasium's reset(seed): seeds a numpy Generator and retries
// _create_track until it succeeds. InternalError only if 100 attempts fail
// (Gymnasium never needed more than 2 in 200 seeds).
StatusOr<Track> GenerateTrack(uint64_t seed);

// Builds the derived data (curbs, tiles) from imported points. Checks what
// the simulator relies on: at least 8 points, finite values, consecutive
// points (wrapping) closer than 4 * kTrackDetailStep. InvalidArgument
// otherwise.
StatusOr<Track> TrackFromPoints(std::vector<TrackPoint> points,
                                std::optional<uint64_t> seed);

}  // namespace xgdrl::env

#endif  // XGDRL_ENV_TRACK_H_
