// CarRacing actions: the continuous (steer, gas, brake) control and the
// 12-action discrete set of the andywu0913 DQN / Portugal et al. 2022
// (car_racing.md 7.2).
#ifndef XGDRL_ENV_ACTION_H_
#define XGDRL_ENV_ACTION_H_

#include <array>
#include <string>
#include <vector>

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

// The paper's set's action `index` (DiscreteActionSet::Create({}, brake)
// .At(index)): InvalidArgument unless 0 < brake <= 1, OutOfRange unless
// 0 <= index < kNumDiscreteActions. The braking actions (0-2, 6-8) brake at
// `brake`.
StatusOr<Action> DiscreteAction(int index, float brake = kPaperBrake);

// A discrete set a preset chooses (env.steer, env.brake): the paper's four
// gas/brake groups in its order (gas with brake, gas, brake, coast), each
// crossed with the steer values, steer fastest; index = group * steer count +
// steer index. Steer {-1, 0, +1} is the paper's set (DiscreteActions()).
// Immutable; copyable.
inline constexpr int kMaxSteerLevels = 9;
class DiscreteActionSet {
 public:
  // The paper's 12 actions, braking at kPaperBrake.
  DiscreteActionSet();

  // Empty `steer` means the paper's {-1, 0, +1}. InvalidArgument unless
  // there are at most kMaxSteerLevels values, each in [-1, 1], strictly
  // increasing, and 0 < brake <= 1.
  static StatusOr<DiscreteActionSet> Create(std::vector<float> steer,
                                            float brake);

  int size() const { return 4 * static_cast<int>(steer_.size()); }
  const std::vector<float>& steer() const { return steer_; }
  // OutOfRange unless 0 <= index < size().
  StatusOr<Action> At(int index) const;
  // Whether the action brakes; false outside [0, size()).
  bool Brakes(int index) const;
  // "left + gas + brake", "right 0.2 + coast" (steer other than
  // -1, 0, +1 is named by its size); "action N" outside [0, size()).
  std::string Name(int index) const;

 private:
  DiscreteActionSet(std::vector<float> steer, float brake);

  std::vector<float> steer_;
  float brake_;
};

}  // namespace xgdrl::env

#endif  // XGDRL_ENV_ACTION_H_
