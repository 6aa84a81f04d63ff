#include "learner/schedule.h"

#include <gtest/gtest.h>

namespace xgdrl::learner {
namespace {

proto::LearnerConfig Budget(uint64_t frames, uint32_t wall_s) {
  proto::LearnerConfig c;
  c.set_learning_rate(2e-4);
  c.set_max_env_frames(frames);
  c.set_max_wall_time_s(wall_s);
  return c;
}

TEST(ScheduleTest, ProgressIsTheLargerShareOfTheLimitsSet) {
  EXPECT_DOUBLE_EQ(BudgetProgress(Budget(1000, 0), 250, 1e9), 0.25);
  EXPECT_DOUBLE_EQ(BudgetProgress(Budget(0, 100), 1 << 30, 40), 0.4);
  EXPECT_DOUBLE_EQ(BudgetProgress(Budget(1000, 100), 250, 40), 0.4);
  EXPECT_DOUBLE_EQ(BudgetProgress(Budget(1000, 100), 900, 40), 0.9);
  // Exactly 1 at a limit and below it one frame short: the learner stops
  // at 1 (Learner::BudgetReached).
  EXPECT_EQ(BudgetProgress(Budget(3000001, 0), 3000001, 0), 1.0);
  EXPECT_LT(BudgetProgress(Budget(3000001, 0), 3000000, 0), 1.0);
  // Past the budget (the last updates before the stop), and none set.
  EXPECT_DOUBLE_EQ(BudgetProgress(Budget(1000, 0), 5000, 0), 1.0);
  EXPECT_DOUBLE_EQ(BudgetProgress(Budget(0, 0), 5000, 500), 0.0);
}

TEST(ScheduleTest, LearningRateIsConstantWithoutAFinalRate) {
  const proto::LearnerConfig c = Budget(0, 100);
  EXPECT_DOUBLE_EQ(ScheduledLearningRate(c, 0.0), 2e-4);
  EXPECT_DOUBLE_EQ(ScheduledLearningRate(c, 1.0), 2e-4);
}

TEST(ScheduleTest, LearningRateMovesLinearlyToTheFinalRate) {
  proto::LearnerConfig c = Budget(0, 100);
  c.set_learning_rate_final(5e-5);
  EXPECT_DOUBLE_EQ(ScheduledLearningRate(c, 0.0), 2e-4);
  EXPECT_DOUBLE_EQ(ScheduledLearningRate(c, 0.5), 1.25e-4);
  EXPECT_DOUBLE_EQ(ScheduledLearningRate(c, 1.0), 5e-5);
  EXPECT_DOUBLE_EQ(ScheduledLearningRate(c, 3.0), 5e-5);
  EXPECT_DOUBLE_EQ(ScheduledLearningRate(c, -1.0), 2e-4);
  // A final rate above the start warms up instead.
  c.set_learning_rate_final(4e-4);
  EXPECT_DOUBLE_EQ(ScheduledLearningRate(c, 0.25), 2.5e-4);
}

}  // namespace
}  // namespace xgdrl::learner
