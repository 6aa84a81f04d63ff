#include "actor/epsilon.h"

#include <algorithm>

namespace xgdrl::actor {

EpsilonSchedule::EpsilonSchedule(const proto::EpsilonSchedule& config)
    : decay_(config.decay()), min_(config.min()), value_(config.start()) {}

void EpsilonSchedule::Step() {
  // As the paper's agent: decay while above the floor, then clamp to it.
  if (value_ > min_) value_ = std::max(min_, value_ * decay_);
  ++steps_;
}

}  // namespace xgdrl::actor
