// StateSpec: the shape of the agent's state and action space, defined once
// for every role. A state is `frame_stack` gray frames of frame_size x
// frame_size bytes, oldest first (a network input of frame_stack x
// frame_size x frame_size floats in [0, 1]); actions are the indices
// [0, num_actions). Built from a RunConfig once (transport::StateSpecOf,
// after ValidateEnvConfig) and passed by value to the env, the replay
// table, the learner, the actor, the explainer and the evaluator, so no two
// of them can disagree. The defaults are the paper's.
#ifndef XGDRL_COMMON_STATE_SPEC_H_
#define XGDRL_COMMON_STATE_SPEC_H_

#include <cstdint>
#include <string>

#include "common/status.h"

namespace xgdrl {

struct StateSpec {
  int frame_stack = 3;
  int frame_size = 96;
  int num_actions = 12;
  // The canvas backend that draws each frame (env/render/canvas.h). Not
  // part of the shape: == ignores it (the backends agree to ~0.001/255).
  std::string state_backend = "cpu";

  // The bounds ValidateStateSpec enforces (and that decoders of peer input
  // may assume after it).
  static constexpr int kMaxFrameStack = 16;
  static constexpr int kMinFrameSize = 8;
  static constexpr int kMaxFrameSize = 1024;
  static constexpr int kMaxActions = 256;

  int64_t frame_pixels() const { return int64_t{frame_size} * frame_size; }
  // Floats of one network input (and bytes of one stacked state).
  int64_t input_size() const { return frame_stack * frame_pixels(); }
  bool operator==(const StateSpec& o) const {
    return frame_stack == o.frame_stack && frame_size == o.frame_size &&
           num_actions == o.num_actions;
  }
  bool operator!=(const StateSpec& o) const { return !(*this == o); }
  // "4x96x96, 12 actions" (for messages and logs).
  std::string ToString() const;
};

// InvalidArgument, naming the field (after `field_prefix`, e.g. "env."),
// unless frame_stack is in [1, 16], frame_size in [8, 1024] and num_actions
// in [1, 256].
Status ValidateStateSpec(const StateSpec& spec,
                         const std::string& field_prefix = "");

}  // namespace xgdrl

#endif  // XGDRL_COMMON_STATE_SPEC_H_
