// NStepAccumulator: turns an episode's one-step transitions into multi-step
// ones (Ape-X style, computed where the experience is made).
//
// For n >= 2, the transition of agent step t is emitted once step t + n - 1
// is known: s = s_t, s' = s_{t+k}, reward = sum_{i<k} gamma^i r_{t+i},
// bootstrap_steps = k, and terminal / truncated / lap_finished /
// next_lap_left are those of step t + k - 1, with k = n. When a step ends
// the episode (any of the three flags), every pending transition is emitted
// with the k that reaches that last step (k = n, n - 1, ..., 1), so terminals
// never bootstrap, truncations bootstrap from the true last state with gamma^k,
// and a lap finished inside the window counts for every transition whose window
// holds it. For n <= 1 each transition passes through unchanged.
//
// Thread-compatible value type.
#ifndef XGDRL_ACTOR_N_STEP_H_
#define XGDRL_ACTOR_N_STEP_H_

#include <cstdint>
#include <deque>
#include <vector>

#include "proto/wire.pb.h"

namespace xgdrl::actor {

class NStepAccumulator {
 public:
  NStepAccumulator(uint32_t n, double gamma) : n_(n), gamma_(gamma) {}

  // Adds the one-step transition of the next agent step (in order) and
  // appends the transitions that became complete to *out.
  void Add(const proto::Transition& step, std::vector<proto::Transition>* out);
  // Forgets pending steps (an episode cut without an end, e.g. on stop).
  void Clear() { pending_.clear(); }
  size_t pending() const { return pending_.size(); }

 private:
  // Emits pending_[0] reaching pending_.back(), then drops it.
  void EmitFront(std::vector<proto::Transition>* out);

  uint32_t n_;
  double gamma_;
  std::deque<proto::Transition> pending_;
};

}  // namespace xgdrl::actor

#endif  // XGDRL_ACTOR_N_STEP_H_
