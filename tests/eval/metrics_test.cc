// eval/metrics.h on hand-computed cases.
#include "eval/metrics.h"

#include <cmath>

#include "gtest/gtest.h"

namespace xgdrl::eval {
namespace {

TEST(MetricsTest, SummaryUsesSampleStdAndMiddleMedian) {
  const Summary even = Summarize({4, 1, 3, 2});
  EXPECT_EQ(even.n, 4);
  EXPECT_DOUBLE_EQ(even.mean, 2.5);
  EXPECT_DOUBLE_EQ(even.std, std::sqrt(5.0 / 3.0));
  EXPECT_DOUBLE_EQ(even.median, 2.5);
  EXPECT_DOUBLE_EQ(even.min, 1);
  EXPECT_DOUBLE_EQ(even.max, 4);
  EXPECT_DOUBLE_EQ(Summarize({3, 1, 2}).median, 2);
  EXPECT_DOUBLE_EQ(Summarize({7}).std, 0);
  EXPECT_EQ(Summarize({}).n, 0);
}

TEST(MetricsTest, BrierIsTheMeanSquaredGap) {
  EXPECT_NEAR(BrierScore({0.9, 0.2, 0.5}, {1, 0, 1}), 0.1, 1e-15);
  // Fractional targets (Monte-Carlo frequencies) are allowed.
  EXPECT_NEAR(BrierScore({0.5, 0.5}, {0.25, 0.75}), 0.0625, 1e-15);
  EXPECT_DOUBLE_EQ(BrierScore({}, {}), 0);
}

TEST(MetricsTest, EceWeighsEachBinsGapByItsCount) {
  // Bins 0, 1 and 9 (p = 1 belongs to the last bin):
  // (|0.05 - 0| + |0.15 - 1| + 2 * |0.975 - 1|) / 4 = 0.2375.
  const std::vector<double> p = {0.05, 0.15, 0.95, 1.0};
  const std::vector<double> y = {0, 1, 1, 1};
  EXPECT_NEAR(ExpectedCalibrationError(p, y), 0.2375, 1e-12);
  const std::vector<ReliabilityBin> bins = ReliabilityBins(p, y, 10);
  ASSERT_EQ(bins.size(), 10u);
  EXPECT_EQ(bins[0].count, 1);
  EXPECT_EQ(bins[1].count, 1);
  EXPECT_EQ(bins[9].count, 2);
  EXPECT_EQ(bins[5].count, 0);
  EXPECT_NEAR(bins[9].mean_predicted, 0.975, 1e-15);
  EXPECT_DOUBLE_EQ(bins[9].mean_observed, 1);
  EXPECT_DOUBLE_EQ(bins[3].lower, 0.3);
  EXPECT_DOUBLE_EQ(bins[3].upper, 0.4);
  // A perfectly calibrated bin contributes nothing; one bin is the gap of
  // the means.
  EXPECT_NEAR(ExpectedCalibrationError({0.3, 0.3}, {0, 0.6}), 0.0, 1e-15);
  EXPECT_NEAR(ExpectedCalibrationError({0.2, 0.8}, {1, 0}, 1), 0.0, 1e-15);
  EXPECT_NEAR(ExpectedCalibrationError({0.2, 0.8}, {1, 0}, 2), 0.8, 1e-15);
  // Out-of-range predictions are binned at the ends.
  EXPECT_EQ(ReliabilityBins({-0.5, 1.5}, {0, 1}, 10)[0].count, 1);
  EXPECT_EQ(ReliabilityBins({-0.5, 1.5}, {0, 1}, 10)[9].count, 1);
}

TEST(MetricsTest, PearsonOnHandComputedSeries) {
  EXPECT_NEAR(*PearsonCorrelation({1, 2, 3}, {2, 4, 6}), 1.0, 1e-15);
  EXPECT_NEAR(*PearsonCorrelation({1, 2, 3}, {3, 2, 1}), -1.0, 1e-15);
  // sxy = 4, sxx = syy = 5.
  EXPECT_NEAR(*PearsonCorrelation({1, 2, 3, 4}, {1, 3, 2, 4}), 0.8, 1e-15);
  EXPECT_FALSE(PearsonCorrelation({1, 2, 3}, {5, 5, 5}).has_value());
  EXPECT_FALSE(PearsonCorrelation({1}, {1}).has_value());
}

TEST(MetricsTest, SpearmanRanksWithAveragedTies) {
  const std::vector<double> ranks = AverageRanks({5, 1, 5, 3});
  EXPECT_EQ(ranks, (std::vector<double>{3.5, 1, 3.5, 2}));
  // Monotone but not linear: rank correlation 1, Pearson below 1.
  EXPECT_NEAR(*SpearmanCorrelation({1, 2, 3}, {1, 8, 27}), 1.0, 1e-15);
  EXPECT_LT(*PearsonCorrelation({1, 2, 3}, {1, 8, 27}), 0.999);
  EXPECT_NEAR(*SpearmanCorrelation({10, 20, 30, 40}, {1, 100, 50, 1000}), 0.8,
              1e-15);
  // y ranks 1.5, 1.5, 3, 4: sxy = 4.5, sxx = 5, syy = 4.5.
  EXPECT_NEAR(*SpearmanCorrelation({1, 2, 3, 4}, {1, 1, 2, 3}),
              4.5 / std::sqrt(22.5), 1e-15);
  EXPECT_FALSE(SpearmanCorrelation({1, 2}, {4, 4}).has_value());
}

// Against 0/1 targets (the Monte-Carlo truth of a greedy policy in a
// deterministic env), an untied estimate that ranks every success above
// every failure scores sqrt(3 n0 n1 / (n^2 - 1)), about sqrt(3 q (1 - q)) at
// success rate q: 0.486 when 914 of 1000 states succeed. The Spearman target
// of 0.5 is then out of reach of any continuous estimate, however good.
TEST(MetricsTest, SpearmanOfAPerfectRankingAgainstBinaryTargetsIsCapped) {
  const int n = 1000, n1 = 914, n0 = n - n1;
  std::vector<double> x, y;
  for (int i = 0; i < n; ++i) {
    x.push_back(i);  // every failure below every success
    y.push_back(i >= n0 ? 1 : 0);
  }
  const double cap = std::sqrt(3.0 * n0 * n1 / (double(n) * n - 1));
  EXPECT_NEAR(*SpearmanCorrelation(x, y), cap, 1e-12);
  EXPECT_NEAR(cap, 0.4856, 1e-4);
  // Only an estimate as coarse as the target itself reaches 1.
  EXPECT_NEAR(*SpearmanCorrelation(y, y), 1.0, 1e-12);
}

}  // namespace
}  // namespace xgdrl::eval
