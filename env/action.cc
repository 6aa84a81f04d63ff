#include "env/action.h"

#include <cmath>
#include <cstdio>
#include <utility>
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
  XG_ASSIGN_OR_RETURN(const DiscreteActionSet set,
                      DiscreteActionSet::Create({}, brake));
  return set.At(index);
}

namespace {

// The paper's groups in index order: (gas, braking).
constexpr std::array<std::pair<float, bool>, 4> kGroups = {
    {{1, true}, {1, false}, {0, true}, {0, false}}};

}  // namespace

DiscreteActionSet::DiscreteActionSet()
    : DiscreteActionSet({-1, 0, 1}, kPaperBrake) {}

DiscreteActionSet::DiscreteActionSet(std::vector<float> steer, float brake)
    : steer_(std::move(steer)), brake_(brake) {}

StatusOr<DiscreteActionSet> DiscreteActionSet::Create(std::vector<float> steer,
                                                      float brake) {
  if (steer.empty()) steer = {-1, 0, 1};
  if (steer.size() > static_cast<size_t>(kMaxSteerLevels)) {
    return InvalidArgumentError(
        "a discrete set takes at most " + std::to_string(kMaxSteerLevels) +
        " steer values, got " + std::to_string(steer.size()));
  }
  for (size_t i = 0; i < steer.size(); ++i) {
    XG_RETURN_IF_ERROR(CheckRange("steer", steer[i], -1.0f, 1.0f));
    if (i > 0 && !(steer[i] > steer[i - 1])) {
      return InvalidArgumentError(
          "the steer values of a discrete set must be strictly increasing");
    }
  }
  if (!(brake > 0 && brake <= 1)) {
    return InvalidArgumentError("discrete action brake " +
                                std::to_string(brake) + " is not in (0, 1]");
  }
  return DiscreteActionSet(std::move(steer), brake);
}

StatusOr<Action> DiscreteActionSet::At(int index) const {
  if (index < 0 || index >= size()) {
    return OutOfRangeError("discrete action index " + std::to_string(index) +
                           " is not in [0, " + std::to_string(size()) + ")");
  }
  const int levels = static_cast<int>(steer_.size());
  const auto& [gas, braking] = kGroups[index / levels];
  return Action{steer_[index % levels], gas, braking ? brake_ : 0.0f};
}

bool DiscreteActionSet::Brakes(int index) const {
  return index >= 0 && index < size() &&
         kGroups[index / static_cast<int>(steer_.size())].second;
}

std::string DiscreteActionSet::Name(int index) const {
  StatusOr<Action> a = At(index);
  if (!a.ok()) return "action " + std::to_string(index);
  std::string name = a->steer < 0   ? "left"
                     : a->steer > 0 ? "right"
                                    : "straight";
  if (a->steer != 0 && std::fabs(a->steer) < 1) {
    char size[16];
    std::snprintf(size, sizeof(size), " %g", std::fabs(a->steer));
    name += size;
  }
  name += a->gas > 0 ? " + gas" : " + coast";
  if (a->brake > 0) name += " + brake";
  return name;
}

}  // namespace xgdrl::env
