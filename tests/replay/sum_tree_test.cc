#include "replay/sum_tree.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "replay/selectors.h"

namespace xgdrl::replay {
namespace {

TEST(SumTreeTest, FindWalksPrefixSums) {
  SumTree tree(5);
  const double v[5] = {1, 0, 2, 3, 4};
  for (int i = 0; i < 5; ++i) tree.Set(i, v[i]);
  EXPECT_DOUBLE_EQ(tree.Total(), 10);
  EXPECT_EQ(tree.Find(0.0), 0u);
  EXPECT_EQ(tree.Find(0.99), 0u);
  EXPECT_EQ(tree.Find(1.0), 2u);  // leaf 1 is empty and never chosen
  EXPECT_EQ(tree.Find(2.99), 2u);
  EXPECT_EQ(tree.Find(3.0), 3u);
  EXPECT_EQ(tree.Find(9.999), 4u);
  EXPECT_EQ(tree.Find(10.0), 4u);  // clamped
  EXPECT_DOUBLE_EQ(tree.Min(), 1);
  tree.Clear(0);
  EXPECT_DOUBLE_EQ(tree.Min(), 2);
  EXPECT_DOUBLE_EQ(tree.Total(), 9);
}

TEST(SumTreeTest, PrioritizedSamplingMatchesProportionsWithinFourSigma) {
  const double alpha = 0.5;
  auto sampler = MakePrioritizedSampler(6, alpha);
  const double priorities[6] = {1, 4, 9, 16, 25, 0};
  for (int i = 0; i < 6; ++i) sampler->Set(i, priorities[i]);
  double total = 0;
  for (double p : priorities) total += std::pow(p, alpha);  // 1+2+3+4+5 = 15
  std::mt19937_64 rng(1234);
  const int n = 60000;
  int counts[6] = {};
  for (int i = 0; i < n; ++i) {
    Sampler::Pick pick = sampler->Sample(&rng);
    ++counts[pick.slot];
    ASSERT_NEAR(pick.probability,
                std::pow(priorities[pick.slot], alpha) / total, 1e-12);
  }
  EXPECT_EQ(counts[5], 0);  // zero priority is never drawn
  for (int i = 0; i < 5; ++i) {
    const double p = std::pow(priorities[i], alpha) / total;
    const double sigma = std::sqrt(n * p * (1 - p));
    EXPECT_NEAR(counts[i], n * p, 4 * sigma) << "slot " << i;
  }
  EXPECT_NEAR(sampler->MinProbability(), 1.0 / 15, 1e-12);
}

TEST(SumTreeTest, UniformSamplerCoversLiveSlotsOnly) {
  auto sampler = MakeUniformSampler(8);
  for (int i = 0; i < 8; ++i) sampler->Set(i, 1.0);
  sampler->Remove(3);
  sampler->Remove(0);
  std::mt19937_64 rng(5);
  int counts[8] = {};
  const int n = 30000;
  for (int i = 0; i < n; ++i) ++counts[sampler->Sample(&rng).slot];
  EXPECT_EQ(counts[0] + counts[3], 0);
  const double p = 1.0 / 6, sigma = std::sqrt(n * p * (1 - p));
  for (int i : {1, 2, 4, 5, 6, 7}) EXPECT_NEAR(counts[i], n * p, 4 * sigma);
}

}  // namespace
}  // namespace xgdrl::replay
