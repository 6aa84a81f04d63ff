// The actor's exploration schedule: epsilon starts at `start` and is
// multiplied by `decay` once per agent step, never going below `min`
// (the paper: 1.0 x 0.9999 per step down to 0.1).
//
// Thread-compatible value type.
#ifndef XGDRL_ACTOR_EPSILON_H_
#define XGDRL_ACTOR_EPSILON_H_

#include <cstdint>

#include "proto/config.pb.h"

namespace xgdrl::actor {

class EpsilonSchedule {
 public:
  // REQUIRES: a schedule accepted by transport::ValidateActorConfig.
  explicit EpsilonSchedule(const proto::EpsilonSchedule& config);

  // The epsilon to use for the next agent step.
  double value() const { return value_; }
  uint64_t steps() const { return steps_; }

  // Advances by one agent step.
  void Step();

 private:
  double decay_;
  double min_;
  double value_;
  uint64_t steps_ = 0;
};

}  // namespace xgdrl::actor

#endif  // XGDRL_ACTOR_EPSILON_H_
