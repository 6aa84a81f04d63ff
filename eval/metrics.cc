#include "eval/metrics.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "common/check.h"

namespace xgdrl::eval {

Summary Summarize(const std::vector<double>& values) {
  Summary s;
  s.n = static_cast<int>(values.size());
  if (values.empty()) return s;
  s.mean = std::accumulate(values.begin(), values.end(), 0.0) / s.n;
  double ss = 0;
  for (double v : values) ss += (v - s.mean) * (v - s.mean);
  s.std = s.n > 1 ? std::sqrt(ss / (s.n - 1)) : 0.0;
  std::vector<double> sorted = values;
  std::sort(sorted.begin(), sorted.end());
  s.median = s.n % 2 == 1 ? sorted[s.n / 2]
                          : 0.5 * (sorted[s.n / 2 - 1] + sorted[s.n / 2]);
  s.min = sorted.front();
  s.max = sorted.back();
  return s;
}

double BrierScore(const std::vector<double>& p, const std::vector<double>& y) {
  XG_CHECK(p.size() == y.size()) << p.size() << " vs " << y.size();
  if (p.empty()) return 0;
  double sum = 0;
  for (size_t i = 0; i < p.size(); ++i) sum += (p[i] - y[i]) * (p[i] - y[i]);
  return sum / static_cast<double>(p.size());
}

std::vector<ReliabilityBin> ReliabilityBins(const std::vector<double>& p,
                                            const std::vector<double>& y,
                                            int bins) {
  XG_CHECK(p.size() == y.size()) << p.size() << " vs " << y.size();
  XG_CHECK(bins >= 1) << bins;
  std::vector<ReliabilityBin> out(bins);
  for (int b = 0; b < bins; ++b) {
    out[b].lower = static_cast<double>(b) / bins;
    out[b].upper = static_cast<double>(b + 1) / bins;
  }
  for (size_t i = 0; i < p.size(); ++i) {
    const double v = std::clamp(p[i], 0.0, 1.0);
    const int b = std::min(static_cast<int>(std::floor(v * bins)), bins - 1);
    ++out[b].count;
    out[b].mean_predicted += p[i];
    out[b].mean_observed += y[i];
  }
  for (ReliabilityBin& b : out) {
    if (b.count == 0) continue;
    b.mean_predicted /= b.count;
    b.mean_observed /= b.count;
  }
  return out;
}

double ExpectedCalibrationError(const std::vector<double>& p,
                                const std::vector<double>& y, int bins) {
  if (p.empty()) return 0;
  double ece = 0;
  for (const ReliabilityBin& b : ReliabilityBins(p, y, bins)) {
    ece += b.count * std::abs(b.mean_predicted - b.mean_observed);
  }
  return ece / static_cast<double>(p.size());
}

std::optional<double> PearsonCorrelation(const std::vector<double>& x,
                                         const std::vector<double>& y) {
  XG_CHECK(x.size() == y.size()) << x.size() << " vs " << y.size();
  const size_t n = x.size();
  if (n < 2) return std::nullopt;
  const double mx = std::accumulate(x.begin(), x.end(), 0.0) / n;
  const double my = std::accumulate(y.begin(), y.end(), 0.0) / n;
  double sxy = 0, sxx = 0, syy = 0;
  for (size_t i = 0; i < n; ++i) {
    sxy += (x[i] - mx) * (y[i] - my);
    sxx += (x[i] - mx) * (x[i] - mx);
    syy += (y[i] - my) * (y[i] - my);
  }
  // Relative threshold: a series constant up to rounding has no correlation.
  if (sxx <= 1e-24 * n || syy <= 1e-24 * n) return std::nullopt;
  return sxy / std::sqrt(sxx * syy);
}

std::vector<double> AverageRanks(const std::vector<double>& values) {
  std::vector<size_t> order(values.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return values[a] < values[b]; });
  std::vector<double> ranks(values.size());
  for (size_t i = 0; i < order.size();) {
    size_t j = i;
    while (j + 1 < order.size() && values[order[j + 1]] == values[order[i]]) {
      ++j;
    }
    // Positions i..j (0-based) share the mean of ranks i+1..j+1.
    const double rank = 0.5 * static_cast<double>(i + j) + 1.0;
    for (size_t k = i; k <= j; ++k) ranks[order[k]] = rank;
    i = j + 1;
  }
  return ranks;
}

std::optional<double> SpearmanCorrelation(const std::vector<double>& x,
                                          const std::vector<double>& y) {
  XG_CHECK(x.size() == y.size()) << x.size() << " vs " << y.size();
  return PearsonCorrelation(AverageRanks(x), AverageRanks(y));
}

}  // namespace xgdrl::eval
