#include "explainer/calibration.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <random>
#include <vector>

namespace xgdrl::explainer {
namespace {

std::vector<double> Values(const proto::MethodCalibration& map) {
  std::vector<double> v;
  for (const proto::CalibrationBlock& b : map.blocks()) v.push_back(b.value());
  return v;
}

TEST(CalibrationTest, IsotonicPoolsAdjacentViolators) {
  // Sorted by x: y = 0, 1, 0, 1, 1 -> blocks {0}, {1, 0} pooled to 0.5, {1, 1}.
  const std::vector<double> x = {0.1, 0.3, 0.2, 0.4, 0.5};
  const std::vector<double> y = {0, 0, 1, 1, 1};
  auto map = FitIsotonic("m", x, y);
  ASSERT_TRUE(map.ok()) << map.status();
  EXPECT_EQ(Values(*map), (std::vector<double>{0.0, 0.5, 1.0}));
  EXPECT_EQ(map->blocks(1).count(), 2u);
  EXPECT_DOUBLE_EQ(map->blocks(1).raw_low(), 0.2);
  EXPECT_DOUBLE_EQ(map->blocks(1).raw_high(), 0.3);
  EXPECT_DOUBLE_EQ(map->base_rate(), 0.6);
  // The step function: below the first block, inside, between and above.
  EXPECT_DOUBLE_EQ(ApplyCalibration(*map, -1).value(), 0.0);
  EXPECT_DOUBLE_EQ(ApplyCalibration(*map, 0.25).value(), 0.5);
  EXPECT_DOUBLE_EQ(ApplyCalibration(*map, 0.35).value(), 0.5);
  EXPECT_DOUBLE_EQ(ApplyCalibration(*map, 9).value(), 1.0);
  EXPECT_EQ(ApplyCalibration(*map, 0.25).bin_states(), 2u);
}

// The isotonic fit minimises the squared error among monotone fits: its
// values are monotone and no worse than any other monotone candidate we
// try, and the pooled means preserve the total.
TEST(CalibrationTest, IsotonicIsMonotoneAndPreservesTheMean) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<double> x, y;
  for (int i = 0; i < 500; ++i) {
    x.push_back(u(rng));
    y.push_back(u(rng) < x.back() * x.back() ? 1.0 : 0.0);
  }
  auto map = FitIsotonic("m", x, y);
  ASSERT_TRUE(map.ok());
  const std::vector<double> v = Values(*map);
  EXPECT_TRUE(std::is_sorted(v.begin(), v.end()));
  double fitted_sum = 0, sse = 0, sse_identity = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    const double f = ApplyCalibration(*map, x[i]).value();
    fitted_sum += f;
    sse += (f - y[i]) * (f - y[i]);
    sse_identity += (x[i] - y[i]) * (x[i] - y[i]);
  }
  double y_sum = 0;
  for (double t : y) y_sum += t;
  EXPECT_NEAR(fitted_sum, y_sum, 1e-9);
  EXPECT_LE(sse, sse_identity);
  for (const proto::CalibrationBlock& b : map->blocks()) {
    EXPECT_LE(b.wilson_low(), b.value());
    EXPECT_GE(b.wilson_high(), b.value());
  }
}

TEST(CalibrationTest, WilsonFractionMatchesTheIntegerFormula) {
  double low, high;
  WilsonFraction(8, 10, &low, &high);
  EXPECT_NEAR(low, 0.4902, 1e-4);  // textbook 95% Wilson for 8/10
  EXPECT_NEAR(high, 0.9433, 1e-4);
  WilsonFraction(0, 0, &low, &high);
  EXPECT_EQ(low, 0);
  EXPECT_EQ(high, 1);
}

TEST(CalibrationTest, PlattRecoversASigmoidAndStaysFiniteOnOneClass) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0.01, 0.99);
  std::vector<double> x, y;
  // True frequency: sigmoid(2 * logit(x) - 1).
  for (int i = 0; i < 4000; ++i) {
    x.push_back(u(rng));
    const double z = std::log(x.back() / (1 - x.back()));
    y.push_back(u(rng) < 1 / (1 + std::exp(-(2 * z - 1))) ? 1.0 : 0.0);
  }
  auto map = FitPlatt("m", x, y);
  ASSERT_TRUE(map.ok()) << map.status();
  EXPECT_NEAR(map->platt_a(), 2.0, 0.25);
  EXPECT_NEAR(map->platt_b(), -1.0, 0.25);
  EXPECT_EQ(map->kind(), proto::MethodCalibration::PLATT);
  auto zeros = FitPlatt("m", {0.2, 0.5, 0.9}, {0, 0, 0});
  ASSERT_TRUE(zeros.ok());
  EXPECT_TRUE(std::isfinite(zeros->platt_b()));
  EXPECT_LT(ApplyCalibration(*zeros, 0.9).value(), 0.9);
}

TEST(CalibrationTest, BadPairsAreRejected) {
  EXPECT_FALSE(FitIsotonic("m", {}, {}).ok());
  EXPECT_FALSE(FitIsotonic("m", {0.5}, {1.5}).ok());
  EXPECT_FALSE(FitIsotonic("m", {NAN}, {1}).ok());
}

TEST(CalibrationTest, FileRoundTripsAndBadFilesAreRefused) {
  proto::CalibrationFile file;
  file.set_format_version(kCalibrationFormatVersion);
  *file.add_methods() = *FitIsotonic("success", {0.1, 0.9}, {0, 1});
  *file.add_methods() = *FitPlatt("learning", {0.2, 0.8}, {0, 1});
  const std::string path = ::testing::TempDir() + "/xgdrl_cal_" +
                           std::to_string(::getpid()) + ".json";
  ASSERT_TRUE(SaveCalibrationFile(path, file).ok());
  auto set = CalibrationSet::Load(path);
  ASSERT_TRUE(set.ok()) << set.status();
  ASSERT_TRUE(set->has("success") && set->has("learning"));
  EXPECT_FALSE(set->has("introspection_rectified"));
  EXPECT_DOUBLE_EQ(set->Apply("success", 0.95).value(), 1.0);
  EXPECT_DOUBLE_EQ(set->Apply("success", 0.05).value(), 0.0);

  // Non-monotone values, an unknown version and garbage are refused.
  proto::CalibrationFile bad = file;
  bad.mutable_methods(0)->mutable_blocks(1)->set_value(-0.5);
  EXPECT_FALSE(CalibrationSet::FromProto(bad).ok());
  bad = file;
  bad.set_format_version(7);
  EXPECT_FALSE(CalibrationSet::FromProto(bad).ok());
  bad = file;
  *bad.add_methods() = file.methods(0);  // repeated name
  EXPECT_FALSE(CalibrationSet::FromProto(bad).ok());
  {
    std::ofstream out(path);
    out << "{ not json";
  }
  EXPECT_EQ(CalibrationSet::Load(path).status().code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(CalibrationSet::Load(path + ".missing").status().code(),
            StatusCode::kNotFound);
  ::unlink(path.c_str());
}

}  // namespace
}  // namespace xgdrl::explainer
