#include "common/seed.h"

#include <gtest/gtest.h>

#include <set>

namespace xgdrl {
namespace {

TEST(SeedTest, DerivedSeedsAreStableAndDistinct) {
  EXPECT_EQ(DeriveSeed(1, {2, 3}), DeriveSeed(1, {2, 3}));
  std::set<uint64_t> seen;
  for (uint64_t run = 0; run < 4; ++run) {
    for (uint64_t actor = 0; actor < 64; ++actor) {
      seen.insert(DeriveSeed(run, {actor}));
    }
  }
  EXPECT_EQ(seen.size(), 4u * 64u);
  EXPECT_NE(DeriveSeed(1, {2, 3}), DeriveSeed(1, {3, 2}));
}

}  // namespace
}  // namespace xgdrl
