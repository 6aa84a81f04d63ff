// CarRacing actions: the continuous (steer, gas, brake) control and the
// 12-action discrete set of the andywu0913 DQN / Portugal et al. 2022
// (car_racing.md 7.2).
#ifndef XGDRL_ENV_ACTION_H_
#define XGDRL_ENV_ACTION_H_

#include <array>
#include <string>

#include "common/status.h"

namespace xgdrl::env {

// Gymnasium's Box(low=(-1,0,0), high=(1,1,1)). steer -1 is full left.
struct Action {
  float steer = 0;
  float gas = 0;
  float brake = 0;
  bool operator==(const Action& o) const {
    return steer == o.steer && gas == o.gas && brake == o.brake;
  }
};

// InvalidArgument when a component is NaN/inf or outside its range.
Status ValidateAction(const Action& action);

// "steer,gas,brake" -> Action (validated). InvalidArgument on bad text.
StatusOr<Action> ParseAction(const std::string& text);

inline constexpr int kNumDiscreteActions = 12;
// The brake of the paper's braking actions.
inline constexpr float kPaperBrake = 0.2f;

// Index order: gas 1 with brake 0.2, gas 1 with brake 0, gas 0 with brake
// 0.2, gas 0 with brake 0; steer -1, 0, +1 fastest.
const std::array<Action, kNumDiscreteActions>& DiscreteActions();

// OutOfRange unless 0 <= index < kNumDiscreteActions; InvalidArgument
// unless 0 < brake <= 1. The braking actions (0-2, 6-8) brake at `brake`.
StatusOr<Action> DiscreteAction(int index, float brake = kPaperBrake);

}  // namespace xgdrl::env

#endif  // XGDRL_ENV_ACTION_H_
