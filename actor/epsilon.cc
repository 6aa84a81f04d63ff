#include "actor/epsilon.h"

#include <algorithm>
#include <cmath>

namespace xgdrl::actor {

EpsilonSchedule::EpsilonSchedule(const proto::EpsilonSchedule& config)
    : clock_(config.clock()),
      start_(config.start()),
      decay_(config.decay()),
      min_(config.min()),
      value_(config.start()) {}

void EpsilonSchedule::Step() {
  // As the paper's agent: decay while above the floor, then clamp to it.
  if (clock_ != proto::GLOBAL_STEPS && value_ > min_) {
    value_ = std::max(min_, value_ * decay_);
  }
  ++steps_;
}

void EpsilonSchedule::ObserveLearnerStep(uint64_t learner_step) {
  if (clock_ != proto::GLOBAL_STEPS) return;
  // Closed form: the step count may jump (a late-joining actor, a resumed
  // learner) and must not depend on how many updates this actor saw.
  value_ = std::max(
      min_, start_ * std::pow(decay_, static_cast<double>(learner_step)));
}

}  // namespace xgdrl::actor
