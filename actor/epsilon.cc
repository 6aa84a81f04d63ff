#include "actor/epsilon.h"

#include <algorithm>
#include <cmath>

namespace xgdrl::actor {

EpsilonSchedule::EpsilonSchedule(const proto::EpsilonSchedule& config,
                                 uint32_t actor_id, uint32_t num_actors)
    : config_(config), value_(config.start()) {
  if (config.apex_base() > 0) {
    const double position =
        num_actors > 1 ? static_cast<double>(actor_id) / (num_actors - 1) : 0;
    floor_ = std::pow(config.apex_base(), 1.0 + config.apex_alpha() * position);
  }
}

double EpsilonSchedule::value() const { return std::max(value_, floor_); }

void EpsilonSchedule::Step() {
  // As the paper's agent: decay while above the floor, then clamp to it.
  if (config_.clock() != proto::GLOBAL_STEPS &&
      config_.clock() != proto::GLOBAL_FRAMES && value_ > config_.min()) {
    value_ = std::max(config_.min(), value_ * config_.decay());
  }
  ++steps_;
}

void EpsilonSchedule::ObserveLearner(uint64_t learner_step,
                                     uint64_t env_frames) {
  // Closed forms: the counts may jump (a late-joining actor, a resumed
  // learner) and must not depend on how many updates this actor saw.
  if (config_.clock() == proto::GLOBAL_STEPS) {
    value_ =
        std::max(config_.min(),
                 config_.start() * std::pow(config_.decay(),
                                            static_cast<double>(learner_step)));
  } else if (config_.clock() == proto::GLOBAL_FRAMES) {
    const double f =
        std::min(1.0, static_cast<double>(env_frames) / config_.decay_frames());
    value_ = config_.start() + f * (config_.min() - config_.start());
  }
}

}  // namespace xgdrl::actor
