// The learner's schedules over its training budget (learner.max_env_frames,
// learner.max_wall_time_s): how far training has come, and the learning
// rate annealed along it (learner.learning_rate_final). Pure functions.
#ifndef XGDRL_LEARNER_SCHEDULE_H_
#define XGDRL_LEARNER_SCHEDULE_H_

#include <cstdint>

#include "proto/config.pb.h"

namespace xgdrl::learner {

// In [0, 1]: the larger of env_frames / max_env_frames and
// wall_time_s / max_wall_time_s over the limits that are set; 0 without a
// budget. The learner stops when it reaches 1.
double BudgetProgress(const proto::LearnerConfig& config, uint64_t env_frames,
                      double wall_time_s);

// learning_rate, or with learning_rate_final > 0 the linear interpolation
// from learning_rate to learning_rate_final at `progress` (clamped to
// [0, 1]).
double ScheduledLearningRate(const proto::LearnerConfig& config,
                             double progress);

}  // namespace xgdrl::learner

#endif  // XGDRL_LEARNER_SCHEDULE_H_
