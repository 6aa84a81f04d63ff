#include "learner/targets.h"

#include <gtest/gtest.h>

#include <vector>

#include "nn/net_config.h"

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
  ComputePTargets(MakeView(b, 0, 3), PTargetMode::kPaper, 0.95f, Map(next), {},
                  &y);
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
  const std::vector<int32_t> greedy = {1, 0, 0, 0};
  ComputePTargets(MakeView(b, 0, 4), PTargetMode::kSuccess, 0.9f, Map(next),
                  {&greedy, 0.0f}, &y);
  EXPECT_FLOAT_EQ(y[0], 0.9f * 0.8f);
  EXPECT_FLOAT_EQ(y[1], 0.0f);  // off track / failed terminal
  EXPECT_FLOAT_EQ(y[2], 0.0f);  // time limit or early end: a failure
  EXPECT_FLOAT_EQ(y[3], 1.0f);  // lap finished
}

TEST(TargetsTest, SuccessModeFollowsTheExplainedPolicyNotTheMaxOfP) {
  BatchScalars b;
  b.Resize(2);
  b.terminal = {0, 0};
  b.truncated = {0, 0};
  b.lap_finished = {0, 0};
  // Q's greedy action at s' is 0, whose P is low; a max over P would say 0.9.
  const auto next = Next({{0.2f, 0.9f, 0.4f}, {0.6f, 0.3f, 0.0f}});
  const std::vector<int32_t> greedy = {0, 1};
  std::vector<float> y;
  ComputePTargets(MakeView(b, 0, 2), PTargetMode::kSuccess, 1.0f, Map(next),
                  {&greedy, 0.0f}, &y);
  EXPECT_FLOAT_EQ(y[0], 0.2f);
  EXPECT_FLOAT_EQ(y[1], 0.3f);
  // Epsilon-greedy at 0.3: 0.7 * P(greedy) + 0.3 * mean_a P.
  ComputePTargets(MakeView(b, 0, 2), PTargetMode::kSuccess, 1.0f, Map(next),
                  {&greedy, 0.3f}, &y);
  EXPECT_FLOAT_EQ(y[0], 0.7f * 0.2f + 0.3f * (1.5f / 3));
  EXPECT_FLOAT_EQ(y[1], 0.7f * 0.3f + 0.3f * (0.9f / 3));
}

// Multi-step items: r is the actor's discounted sum over k steps, and the
// flags are those of the k-th step.
TEST(TargetsTest, NStepTargetsDiscountByGammaToTheK) {
  BatchScalars b;
  b.Resize(4);
  b.actions = {0, 0, 0, 0};
  b.rewards = {3.0f, 2.0f, 1.5f, 1.0f};
  b.bootstrap_steps = {3, 2, 1, 2};
  b.terminal = {0, 1, 0, 0};   // item 1: off track within its 2 steps
  b.truncated = {0, 0, 1, 0};  // item 2: time limit at its single step
  b.lap_finished = {0, 0, 0, 1};
  b.terminal[3] = 1;  // a lap finish is terminal
  const auto next = Next({{2.0f, 1.0f}, {9, 9}, {4.0f, 8.0f}, {9, 9}});
  std::vector<float> y;
  ComputeQTargets(MakeView(b, 0, 4), 0.5f, Map(next), nullptr, &y);
  EXPECT_FLOAT_EQ(y[0], 3.0f + 0.125f * 2.0f);  // gamma^3 * max Q
  EXPECT_FLOAT_EQ(y[1], 2.0f);                  // terminal: no bootstrap
  EXPECT_FLOAT_EQ(y[2], 1.5f + 0.5f * 8.0f);    // truncated bootstraps, k = 1
  EXPECT_FLOAT_EQ(y[3], 1.0f);
  const auto p_next =
      Next({{0.5f, 0.25f}, {0.9f, 0.9f}, {0.9f, 0.9f}, {0.1f, 0.1f}});
  const std::vector<int32_t> greedy = {1, 0, 0, 0};
  ComputePTargets(MakeView(b, 0, 4), PTargetMode::kSuccess, 0.5f, Map(p_next),
                  {&greedy, 0.0f}, &y);
  EXPECT_FLOAT_EQ(y[0], 0.125f * 0.25f);
  EXPECT_FLOAT_EQ(y[1], 0.0f);  // failed end inside the window
  EXPECT_FLOAT_EQ(y[2], 0.0f);  // truncation is a failure for success
  EXPECT_FLOAT_EQ(y[3], 0.5f);  // lap 1 step after s': gamma^(k-1)
}

// A truncation with time left at s' is one of the paper's early-end rules,
// not the end of the attempt under Gymnasium's rules: it bootstraps. With
// no time left it is the time limit: a failure.
TEST(TargetsTest, SuccessBootstrapsThroughEarlyEndsButNotTheTimeLimit) {
  BatchScalars b;
  b.Resize(2);
  b.terminal = {0, 0};
  b.truncated = {1, 1};
  b.lap_finished = {0, 0};
  const auto next = Next({{0.6f, 0.2f}, {0.6f, 0.2f}});
  const std::vector<int32_t> greedy = {0, 0};
  const std::vector<float> time_left = {0.4f, 0.0f};
  std::vector<float> y;
  ComputePTargets(MakeView(b, 0, 2), PTargetMode::kSuccess, 1.0f, Map(next),
                  {&greedy, 0.0f, time_left.data()}, &y);
  EXPECT_FLOAT_EQ(y[0], 0.6f);
  EXPECT_FLOAT_EQ(y[1], 0.0f);
}

TEST(TargetsTest, TimeLeftFractionCountsFramesAndStopsAtZero) {
  EXPECT_FLOAT_EQ(nn::TimeLeftFraction(0, 3, 1000), 1.0f);
  EXPECT_FLOAT_EQ(nn::TimeLeftFraction(100, 3, 1000), 0.7f);
  EXPECT_FLOAT_EQ(nn::TimeLeftFraction(400, 3, 1000), 0.0f);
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
