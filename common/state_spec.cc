#include "common/state_spec.h"

namespace xgdrl {

std::string StateSpec::ToString() const {
  const std::string s = std::to_string(frame_size);
  return std::to_string(frame_stack) + "x" + s + "x" + s + ", " +
         std::to_string(num_actions) + " actions";
}

Status ValidateStateSpec(const StateSpec& spec,
                         const std::string& field_prefix) {
  auto range = [&](const char* name, int value, int lo, int hi) -> Status {
    if (value >= lo && value <= hi) return Status::Ok();
    return InvalidArgumentError(field_prefix + name + " must be in [" +
                                std::to_string(lo) + ", " + std::to_string(hi) +
                                "], got " + std::to_string(value));
  };
  XG_RETURN_IF_ERROR(
      range("frame_stack", spec.frame_stack, 1, StateSpec::kMaxFrameStack));
  XG_RETURN_IF_ERROR(range("frame_size", spec.frame_size,
                           StateSpec::kMinFrameSize, StateSpec::kMaxFrameSize));
  return range("num_actions", spec.num_actions, 1, StateSpec::kMaxActions);
}

}  // namespace xgdrl
