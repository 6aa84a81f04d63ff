#include "learner/schedule.h"

#include <algorithm>

namespace xgdrl::learner {

double BudgetProgress(const proto::LearnerConfig& config, uint64_t env_frames,
                      double wall_time_s) {
  double progress = 0;
  if (config.max_env_frames() > 0) {
    progress = std::max(progress, double(env_frames) / config.max_env_frames());
  }
  if (config.max_wall_time_s() > 0) {
    progress = std::max(progress, wall_time_s / config.max_wall_time_s());
  }
  return std::clamp(progress, 0.0, 1.0);
}

double ScheduledLearningRate(const proto::LearnerConfig& config,
                             double progress) {
  if (config.learning_rate_final() <= 0) return config.learning_rate();
  const double t = std::clamp(progress, 0.0, 1.0);
  return config.learning_rate() +
         t * (config.learning_rate_final() - config.learning_rate());
}

}  // namespace xgdrl::learner
