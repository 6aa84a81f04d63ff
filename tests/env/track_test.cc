#include "env/track.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numeric>

namespace xgdrl::env {
namespace {

struct Reference {
  uint64_t seed;
  int tiles;
  int curbs;
  int attempts;
  TrackPoint first;
  TrackPoint middle;  // points[N / 2]
  double sum_x;
};

// Printed by a line-by-line Python port of Gymnasium's _create_track run on
// numpy's Generator(PCG64(SeedSequence(seed))) (car_racing.md 10: seed 0 is
// N 319, 75 curbs, track[0] (220.385, -52.164), beta -0.08902).
const Reference kReferences[] = {
    {0,
     319,
     75,
     1,
     {-0.24767602953826717, -0.08902079459066227, 220.3853777482272,
      -52.16356239328516},
     {2.5714931402050407, 3.857847156676887, -101.9194265907334,
      64.17201312348678},
     16950.959265102254},
    {36,
     290,
     61,
     2,
     {-0.25412777057032443, -1.2010897046277145, 137.94457693722507,
      -33.71783122102789},
     {2.3114959569276934, 2.3743378270698914, -77.12659526710394,
      79.2133911081173},
     6972.632752972362},
    {1099511627779ULL,
     294,
     70,
     1,
     {-0.25690947266037956, -0.09335076394552888, 219.96120207124375,
      -54.21663759635622},
     {2.9356728917284687, 3.4093966321282356, -137.36618971394483,
      25.502425904799424},
     13702.064984776818},
};

void ExpectSamePoint(const TrackPoint& a, const TrackPoint& b) {
  EXPECT_EQ(a.alpha, b.alpha);
  EXPECT_EQ(a.beta, b.beta);
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.y, b.y);
}

TEST(TrackTest, MatchesGymnasiumSeedsBitwise) {
  for (const Reference& ref : kReferences) {
    SCOPED_TRACE(ref.seed);
    StatusOr<Track> t = GenerateTrack(ref.seed);
    ASSERT_TRUE(t.ok()) << t.status();
    EXPECT_EQ(t->num_tiles(), ref.tiles);
    EXPECT_EQ(t->num_curbs(), ref.curbs);
    EXPECT_EQ(t->attempts, ref.attempts);
    ExpectSamePoint(t->points.front(), ref.first);
    ExpectSamePoint(t->points[t->num_tiles() / 2], ref.middle);
    double sum_x = 0;
    for (const TrackPoint& p : t->points) sum_x += p.x;
    EXPECT_EQ(sum_x, ref.sum_x);
  }
}

TEST(TrackTest, SameSeedSameTrack) {
  StatusOr<Track> a = GenerateTrack(12345);
  StatusOr<Track> b = GenerateTrack(12345);
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_EQ(a->num_tiles(), b->num_tiles());
  for (int i = 0; i < a->num_tiles(); ++i) {
    ExpectSamePoint(a->points[i], b->points[i]);
  }
  EXPECT_EQ(a->border, b->border);
}

TEST(TrackTest, InvariantsHoldOverManySeeds) {
  int min_tiles = 1 << 30, max_tiles = 0, retried = 0;
  for (uint64_t seed = 0; seed < 120; ++seed) {
    SCOPED_TRACE(seed);
    StatusOr<Track> t = GenerateTrack(seed);
    ASSERT_TRUE(t.ok()) << t.status();
    const int n = t->num_tiles();
    min_tiles = std::min(min_tiles, n);
    max_tiles = std::max(max_tiles, n);
    retried += t->attempts > 1 ? 1 : 0;
    ASSERT_EQ(t->border.size(), static_cast<size_t>(n));
    ASSERT_EQ(t->tiles.size(), static_cast<size_t>(n));
    // Every segment (excluding the glued seam) is one 3.5-unit step.
    for (int i = 1; i < n; ++i) {
      const double d = std::hypot(t->points[i].x - t->points[i - 1].x,
                                  t->points[i].y - t->points[i - 1].y);
      ASSERT_NEAR(d, kTrackDetailStep, 1e-9) << "segment " << i;
    }
    // Closed loop: Gymnasium's glue check passed, and the seam is short.
    const TrackPoint& f = t->points.front();
    const TrackPoint& l = t->points.back();
    const double glue = std::hypot(std::cos(f.beta) * (f.x - l.x),
                                   std::sin(f.beta) * (f.y - l.y));
    EXPECT_LE(glue, kTrackDetailStep);
    EXPECT_LT(std::hypot(f.x - l.x, f.y - l.y), 3 * kTrackDetailStep);
    // The track starts just below the x axis heading up (start line at -15deg).
    EXPECT_GT(f.x, 0);
    EXPECT_LT(f.y, 0);
    // Each tile quad is centred on its two points, road half-width apart.
    const TileGeometry& g = t->tiles[5];
    EXPECT_NEAR(
        std::hypot(g.quad[0][0] - g.quad[1][0], g.quad[0][1] - g.quad[1][1]),
        2 * kTrackWidth, 1e-9);
  }
  // car_racing.md 3.8: 224..366 tiles over 200 seeds, ~5% retries.
  EXPECT_GE(min_tiles, 200);
  EXPECT_LE(max_tiles, 400);
  EXPECT_GT(retried, 0);
  EXPECT_LT(retried, 20);
}

TEST(TrackTest, RoadQuadsFollowGymnasiumOrderAndColours) {
  StatusOr<Track> t = GenerateTrack(0);
  ASSERT_TRUE(t.ok());
  std::vector<int> tile_to_quad;
  const std::vector<RoadQuad> quads = t->RoadQuads(&tile_to_quad);
  EXPECT_EQ(quads.size(), 319u + 75u);
  EXPECT_EQ(tile_to_quad[0], 0);
  EXPECT_EQ(quads[tile_to_quad[0]].color, (Rgb{102, 102, 102}));
  EXPECT_EQ(quads[tile_to_quad[1]].color, (Rgb{104, 104, 104}));
  EXPECT_EQ(quads[tile_to_quad[2]].color, (Rgb{107, 107, 107}));
  for (int i = 0; i + 1 < t->num_tiles(); ++i) {
    const int gap = tile_to_quad[i + 1] - tile_to_quad[i];
    ASSERT_EQ(gap, t->border[i] ? 2 : 1);
    if (t->border[i]) {
      EXPECT_EQ(quads[tile_to_quad[i] + 1].color,
                i % 2 == 0 ? (Rgb{255, 255, 255}) : (Rgb{255, 0, 0}));
    }
  }
}

TEST(TrackTest, FromPointsRejectsBadInput) {
  StatusOr<Track> t = GenerateTrack(3);
  ASSERT_TRUE(t.ok());
  std::vector<TrackPoint> few(t->points.begin(), t->points.begin() + 5);
  EXPECT_EQ(TrackFromPoints(few, std::nullopt).status().code(),
            StatusCode::kInvalidArgument);
  std::vector<TrackPoint> nan = t->points;
  nan[7].beta = std::nan("");
  EXPECT_EQ(TrackFromPoints(nan, std::nullopt).status().code(),
            StatusCode::kInvalidArgument);
  std::vector<TrackPoint> open(t->points.begin(), t->points.begin() + 100);
  EXPECT_EQ(TrackFromPoints(open, std::nullopt).status().code(),
            StatusCode::kInvalidArgument);
  StatusOr<Track> same = TrackFromPoints(t->points, 3);
  ASSERT_TRUE(same.ok());
  EXPECT_EQ(same->border, t->border);
}

}  // namespace
}  // namespace xgdrl::env
