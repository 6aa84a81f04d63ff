#include "learner/targets.h"

#include <gtest/gtest.h>

#include <vector>

namespace xgdrl::learner {
namespace {

// Three transitions: plain, terminal, truncated; 3 actions.
BatchScalars ThreeItems() {
  BatchScalars b;
  b.Resize(3);
  b.actions = {0, 1, 2};
  b.rewards = {1.0f, -2.0f, 0.5f};
  b.terminal = {0, 1, 0};
  b.truncated = {0, 0, 1};
  b.lap_finished = {0, 0, 0};
  b.importance_weights = {1, 1, 1};
  return b;
}

// num_actions x n column-major: column i = next-state values of item i.
nn::MatrixT<float> Next(std::vector<std::vector<float>> columns) {
  nn::MatrixT<float> m(columns[0].size(), columns.size());
  for (size_t i = 0; i < columns.size(); ++i) {
    for (size_t a = 0; a < columns[i].size(); ++a) m(a, i) = columns[i][a];
  }
  return m;
}

nn::ConstMatrixMapT<float> Map(const nn::MatrixT<float>& m) {
  return nn::ConstMatrixMapT<float>(m.data(), m.rows(), m.cols());
}

TEST(TargetsTest, DqnBootstrapsUnlessTerminalAndTruncatedBootstraps) {
  const BatchScalars b = ThreeItems();
  const auto next = Next({{0.1f, 2.0f, -1.0f}, {5, 5, 5}, {3.0f, 4.0f, 1.0f}});
  std::vector<float> y;
  ComputeQTargets(MakeView(b, 0, 3), 0.5f, Map(next), nullptr, &y);
  ASSERT_EQ(y.size(), 3u);
  EXPECT_FLOAT_EQ(y[0], 1.0f + 0.5f * 2.0f);
  EXPECT_FLOAT_EQ(y[1], -2.0f);  // terminal: r only
  EXPECT_FLOAT_EQ(y[2], 0.5f + 0.5f * 4.0f);
}

TEST(TargetsTest, DoubleDqnEvaluatesTheOnlineGreedyActionWithTheTarget) {
  const BatchScalars b = ThreeItems();
  const auto online = Next({{9.0f, 0.0f, 0.0f}, {0, 0, 0}, {0.0f, 0.0f, 7.0f}});
  const auto target =
      Next({{0.1f, 2.0f, -1.0f}, {5, 5, 5}, {3.0f, 4.0f, 1.0f}});
  std::vector<int32_t> greedy;
  ArgmaxPerColumn(Map(online), &greedy);
  EXPECT_EQ(greedy, (std::vector<int32_t>{0, 0, 2}));
  std::vector<float> y;
  ComputeQTargets(MakeView(b, 0, 3), 0.5f, Map(target), &greedy, &y);
  EXPECT_FLOAT_EQ(y[0], 1.0f + 0.5f * 0.1f);  // not the max (2.0)
  EXPECT_FLOAT_EQ(y[1], -2.0f);
  EXPECT_FLOAT_EQ(y[2], 0.5f + 0.5f * 1.0f);
}

TEST(TargetsTest, ArgmaxTakesTheLowestIndexOnTies) {
  const auto m = Next({{1.0f, 3.0f, 3.0f}});
  std::vector<int32_t> greedy;
  ArgmaxPerColumn(Map(m), &greedy);
  EXPECT_EQ(greedy, std::vector<int32_t>{1});
}

TEST(TargetsTest, PaperModeUsesTheRewardAndMaxOfTheTargetP) {
  const BatchScalars b = ThreeItems();
  const auto next = Next({{0.2f, 0.9f, 0.1f}, {1, 1, 1}, {0.3f, 0.6f, 0.4f}});
  std::vector<float> y;
  ComputePTargets(MakeView(b, 0, 3), PTargetMode::kPaper, 0.95f, Map(next), &y);
  EXPECT_FLOAT_EQ(y[0], 1.0f + 0.95f * 0.9f);  // > 1: the paper's saturation
  EXPECT_FLOAT_EQ(y[1], -2.0f);
  EXPECT_FLOAT_EQ(y[2], 0.5f + 0.95f * 0.6f);  // truncated bootstraps
}

TEST(TargetsTest, SuccessModeIsOneAtTheLapZeroAtAFailedEnd) {
  BatchScalars b;
  b.Resize(4);
  b.actions = {0, 0, 0, 0};
  b.rewards = {7, 7, 7, 7};  // rewards play no part
  b.terminal = {0, 1, 0, 1};
  b.truncated = {0, 0, 1, 0};
  b.lap_finished = {0, 0, 0, 1};
  const auto next =
      Next({{0.2f, 0.8f}, {0.9f, 0.9f}, {0.9f, 0.9f}, {0.5f, 0.5f}});
  std::vector<float> y;
  ComputePTargets(MakeView(b, 0, 4), PTargetMode::kSuccess, 0.9f, Map(next),
                  &y);
  EXPECT_FLOAT_EQ(y[0], 0.9f * 0.8f);
  EXPECT_FLOAT_EQ(y[1], 0.0f);  // off track / failed terminal
  EXPECT_FLOAT_EQ(y[2], 0.0f);  // time limit or early end: a failure
  EXPECT_FLOAT_EQ(y[3], 1.0f);  // lap finished
}

TEST(TargetsTest, ViewsSelectASubrange) {
  const BatchScalars b = ThreeItems();
  const ScalarsView v = MakeView(b, 1, 2);
  EXPECT_EQ(v.n, 2);
  EXPECT_EQ(v.actions[0], 1);
  EXPECT_FLOAT_EQ(v.rewards[1], 0.5f);
  const auto next = Next({{5, 5, 5}, {3.0f, 4.0f, 1.0f}});
  std::vector<float> y;
  ComputeQTargets(v, 1.0f, Map(next), nullptr, &y);
  EXPECT_EQ(y, (std::vector<float>{-2.0f, 4.5f}));
}

}  // namespace
}  // namespace xgdrl::learner
