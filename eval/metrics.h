// Scoring functions of the evaluator: summary statistics of episode returns
// and the calibration scores of a probability estimate p against a target y
// in [0, 1] (a Monte-Carlo success frequency, or a 0/1 outcome).
//
//   Brier     mean (p_i - y_i)^2
//   ECE       sum over bins b of (n_b / n) * |mean p in b - mean y in b|,
//             bins of equal width on p over [0, 1]: bin = min(floor(p*B),
//             B - 1), p clamped to [0, 1] first (so p = 1 is in the last bin)
//   Pearson   cov(p, y) / (sd(p) sd(y))
//   Spearman  Pearson of the ranks, ties given their average rank
//
// Correlations are undefined (std::nullopt) for fewer than 2 pairs or a
// constant series. Pure functions; thread-safe.
#ifndef XGDRL_EVAL_METRICS_H_
#define XGDRL_EVAL_METRICS_H_

#include <optional>
#include <vector>

namespace xgdrl::eval {

struct Summary {
  int n = 0;
  double mean = 0;
  double std = 0;  // sample standard deviation (n - 1); 0 for n < 2
  double median = 0;
  double min = 0;
  double max = 0;
};

// All zeros for an empty input.
Summary Summarize(const std::vector<double>& values);

// REQUIRES (all below): p.size() == y.size(). Empty input gives 0 for the
// Brier score and ECE.
double BrierScore(const std::vector<double>& p, const std::vector<double>& y);

struct ReliabilityBin {
  double lower = 0;  // bin edges on p
  double upper = 0;
  int count = 0;
  double mean_predicted = 0;  // 0 when count == 0
  double mean_observed = 0;
};

// REQUIRES: bins >= 1.
std::vector<ReliabilityBin> ReliabilityBins(const std::vector<double>& p,
                                            const std::vector<double>& y,
                                            int bins);
// ECE of the bins above (10 bins by default, as reported).
double ExpectedCalibrationError(const std::vector<double>& p,
                                const std::vector<double>& y, int bins = 10);

std::optional<double> PearsonCorrelation(const std::vector<double>& x,
                                         const std::vector<double>& y);
std::optional<double> SpearmanCorrelation(const std::vector<double>& x,
                                          const std::vector<double>& y);

// 1-based ranks with ties averaged (the ranks Spearman uses).
std::vector<double> AverageRanks(const std::vector<double>& values);

}  // namespace xgdrl::eval

#endif  // XGDRL_EVAL_METRICS_H_
