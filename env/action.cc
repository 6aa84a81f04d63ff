#include "env/action.h"

#include <cmath>
#include <vector>

#include "common/flags.h"

namespace xgdrl::env {
namespace {

Status CheckRange(const char* name, float v, float lo, float hi) {
  if (!std::isfinite(v) || v < lo || v > hi) {
    return InvalidArgumentError(
        std::string("action ") + name + " = " + std::to_string(v) +
        " is not in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  }
  return Status::Ok();
}

}  // namespace

Status ValidateAction(const Action& action) {
  XG_RETURN_IF_ERROR(CheckRange("steer", action.steer, -1.0f, 1.0f));
  XG_RETURN_IF_ERROR(CheckRange("gas", action.gas, 0.0f, 1.0f));
  XG_RETURN_IF_ERROR(CheckRange("brake", action.brake, 0.0f, 1.0f));
  return Status::Ok();
}

StatusOr<Action> ParseAction(const std::string& text) {
  XG_ASSIGN_OR_RETURN(std::vector<double> v, ParseDoubleList(text));
  if (v.size() != 3) {
    return InvalidArgumentError("action \"" + text +
                                "\" must be STEER,GAS,BRAKE");
  }
  const Action a{static_cast<float>(v[0]), static_cast<float>(v[1]),
                 static_cast<float>(v[2])};
  XG_RETURN_IF_ERROR(ValidateAction(a));
  return a;
}

const std::array<Action, kNumDiscreteActions>& DiscreteActions() {
  static const std::array<Action, kNumDiscreteActions> actions = {{
      {-1, 1, 0.2f},
      {0, 1, 0.2f},
      {1, 1, 0.2f},
      {-1, 1, 0},
      {0, 1, 0},
      {1, 1, 0},
      {-1, 0, 0.2f},
      {0, 0, 0.2f},
      {1, 0, 0.2f},
      {-1, 0, 0},
      {0, 0, 0},
      {1, 0, 0},
  }};
  return actions;
}

StatusOr<Action> DiscreteAction(int index, float brake) {
  if (index < 0 || index >= kNumDiscreteActions) {
    return OutOfRangeError("discrete action index " + std::to_string(index) +
                           " is not in [0, " +
                           std::to_string(kNumDiscreteActions) + ")");
  }
  if (!(brake > 0 && brake <= 1)) {
    return InvalidArgumentError("discrete action brake " +
                                std::to_string(brake) + " is not in (0, 1]");
  }
  Action a = DiscreteActions()[index];
  if (a.brake > 0) a.brake = brake;
  return a;
}

}  // namespace xgdrl::env
