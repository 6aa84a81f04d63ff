// The actor's exploration schedule: epsilon starts at `start` and is
// multiplied by `decay` once per step, never going below `min` (the paper:
// 1.0 x 0.9999 per agent step down to 0.1). The clock (proto EpsilonClock)
// says whose steps count: ACTOR_STEPS (default) this actor's own agent
// steps, counted by Step(); GLOBAL_STEPS the learner step of the newest
// weights, given to ObserveLearnerStep() (epsilon = max(min, start *
// decay^learner_step)), so N actors together follow one agent's schedule.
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
  uint64_t steps() const { return steps_; }  // agent steps of this actor

  // Advances by one agent step (counted by steps(); changes value() only
  // with the ACTOR_STEPS clock).
  void Step();
  // With the GLOBAL_STEPS clock, sets value() from the learner step of newly
  // installed weights; otherwise does nothing.
  void ObserveLearnerStep(uint64_t learner_step);

 private:
  proto::EpsilonClock clock_;
  double start_;
  double decay_;
  double min_;
  double value_;
  uint64_t steps_ = 0;
};

}  // namespace xgdrl::actor

#endif  // XGDRL_ACTOR_EPSILON_H_
