// The actor's exploration schedule. The clock (proto EpsilonClock) says
// whose steps count:
// * ACTOR_STEPS (default): epsilon starts at `start` and is multiplied by
//   `decay` once per agent step of this actor (Step()), never below `min`
//   (the paper: 1.0 x 0.9999 per agent step down to 0.1);
// * GLOBAL_STEPS: max(min, start * decay^learner_step), the learner step of
//   the newest weights given to ObserveLearner(), so N actors together
//   follow one agent's schedule;
// * GLOBAL_FRAMES: linear from start to min over decay_frames env frames of
//   the whole cluster (WeightsUpdate.env_frames, given to ObserveLearner()).
// With Ape-X floors (apex_base > 0), actor i of N never explores less than
// apex_base^(1 + apex_alpha * i / (N - 1)) (N = 1: apex_base).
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
  // actor_id / num_actors place this actor for the Ape-X floor.
  explicit EpsilonSchedule(const proto::EpsilonSchedule& config,
                           uint32_t actor_id = 0, uint32_t num_actors = 1);

  // The epsilon to use for the next agent step.
  double value() const;
  uint64_t steps() const { return steps_; }  // agent steps of this actor
  double floor() const { return floor_; }    // Ape-X floor (0: none)

  // Advances by one agent step (counted by steps(); changes value() only
  // with the ACTOR_STEPS clock).
  void Step();
  // With a GLOBAL_* clock, sets value() from the newest weights' learner
  // step and cluster env frames; otherwise does nothing.
  void ObserveLearner(uint64_t learner_step, uint64_t env_frames);

 private:
  proto::EpsilonSchedule config_;
  double value_;
  double floor_ = 0;
  uint64_t steps_ = 0;
};

}  // namespace xgdrl::actor

#endif  // XGDRL_ACTOR_EPSILON_H_
