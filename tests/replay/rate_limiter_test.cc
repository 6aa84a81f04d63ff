#include "replay/rate_limiter.h"

#include <gtest/gtest.h>

#include <random>

namespace xgdrl::replay {
namespace {

TEST(RateLimiterTest, MinSizeGatesSamplingAndAllowsWarmUpInserts) {
  RateLimiter limiter(/*spi=*/4, /*min_size=*/10, /*buffer=*/8);
  EXPECT_FALSE(limiter.CanSample(9, 1));
  EXPECT_TRUE(limiter.CanInsert(0, 10));  // warm-up is never blocked
  limiter.RecordInsert(10);
  EXPECT_TRUE(limiter.CanSample(10, 8));
  EXPECT_FALSE(limiter.CanSample(10, 9));  // error would drop below -8
  EXPECT_TRUE(limiter.CanInsert(10, 2));   // error 8 <= 8
  EXPECT_FALSE(limiter.CanInsert(10, 3));  // error 12 > 8
  EXPECT_EQ(limiter.MaxInsertBatch(), 4u);
}

TEST(RateLimiterTest, ZeroRatioOnlyChecksMinSize) {
  RateLimiter limiter(0, 5, 0);
  EXPECT_TRUE(limiter.CanInsert(1000, 1000));
  EXPECT_FALSE(limiter.CanSample(4, 1));
  EXPECT_TRUE(limiter.CanSample(5, 1000000));
}

// Deterministic simulation: `actors` inserters of 10-transition chunks and one
// learner of 16-sample batches, scheduled in a seeded random order, each
// acting only when the limiter allows. Whatever the number and speed of the
// actors, samples/inserts stays within the error buffer of the target.
void Simulate(int actors, uint64_t seed) {
  const double spi = 2.0, buffer = 64.0;
  const uint64_t min_size = 100, chunk = 10, batch = 16;
  RateLimiter limiter(spi, min_size, buffer);
  uint64_t size = 0;
  const uint64_t capacity = 1000;
  std::mt19937_64 rng(seed);
  // Actors are 4x as likely to get a turn as the learner each.
  std::discrete_distribution<int> who({1.0, 4.0 * actors});
  int blocked_inserts = 0, blocked_samples = 0;
  for (int tick = 0; tick < 200000; ++tick) {
    if (who(rng) == 1) {
      if (limiter.CanInsert(size, chunk)) {
        limiter.RecordInsert(chunk);
        size = std::min(capacity, size + chunk);
      } else {
        ++blocked_inserts;
      }
    } else if (limiter.CanSample(size, batch)) {
      limiter.RecordSample(batch);
    } else {
      ++blocked_samples;
    }
    // The invariant Reverb guarantees, checked at every step.
    ASSERT_LE(limiter.Error(), buffer);
    if (size >= min_size) {
      ASSERT_GE(limiter.Error(), -buffer);
    }
  }
  EXPECT_GT(blocked_inserts, 0) << "actors never had to wait";
  const double inserts = static_cast<double>(limiter.inserts());
  const double samples = static_cast<double>(limiter.samples());
  EXPECT_GT(inserts, 10000);
  // samples = spi * (inserts - min_size) +- buffer.
  EXPECT_NEAR(samples, spi * (inserts - min_size), buffer) << actors;
}

TEST(RateLimiterTest, RatioHoldsWithinToleranceForOneActor) { Simulate(1, 1); }
TEST(RateLimiterTest, RatioHoldsWithinToleranceForEightActors) {
  Simulate(8, 2);
}

}  // namespace
}  // namespace xgdrl::replay
