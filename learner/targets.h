// Regression targets of the Q- and P-networks for one sampled batch.
//
// Bootstrapping rules (SampledItem flags, proto/wire.proto). A transition
// spans k = bootstrap_steps agent steps (multi-step returns, computed by the
// actors: r is already sum_{i<k} gamma^i r_i, and the flags describe the
// last of the k steps), so every bootstrap is discounted by gamma^k:
// * Q:                   y = r                                if terminal
//                        y = r + gamma^k * Q_target(s', a*)   otherwise
//   with a* = argmax_a Q_target(s', a) (DQN) or argmax_a Q_online(s', a)
//   (Double DQN). A truncated transition (time limit or the paper's early-end
//   rules) bootstraps: the authors' code stored early ends with done=False,
//   and a time limit is not a property of the state.
// * P, kPaper:           y = r                                if terminal
//                        y = r + gamma_p^k * max_a P_target(s', a) otherwise
//   (the authors' learning-based P: phi is the step reward; truncated
//   bootstraps as for Q).
// * P, kSuccess:         y = gamma_p^(k-1)       if lap_finished (in the k
// steps)
//                        y = 0        if terminal, or truncated by the time
//                                     limit (no time left at s')
//                        y = gamma_p^k * E_{a'~pi} P_target(s', a') otherwise
//   with pi the explained policy, epsilon-greedy on Q at policy_epsilon:
//   E = (1 - eps) P_target(s', greedy) + eps * mean_a P_target(s', a). So
//   P(s, a) is the (gamma_p-discounted) probability that the agent finishes
//   the lap within the episode's frame limit after taking a in s (not the
//   chance under the policy greedy in P, which a max would give). Success is
//   judged by Gymnasium's rules: a truncation by one of the paper's early-end
//   rules (time left at s') is a training device, not the end of the
//   attempt, so it bootstraps like any other step; with no time input given
//   (next_time_left null) every truncation counts as a failure. The k - 1
//   actions inside a multi-step window are the behaviour policy's (the
//   actors' epsilon), not pi's: a small bias once epsilon is small.
// Network outputs are num_actions x n column-major (nn::Network::Forward).
// Pure functions; thread-compatible.
#ifndef XGDRL_LEARNER_TARGETS_H_
#define XGDRL_LEARNER_TARGETS_H_

#include <cstdint>
#include <vector>

#include "nn/types.h"

namespace xgdrl::learner {

enum class PTargetMode { kPaper, kSuccess };

// The per-transition scalars of a batch (no pixels). Parallel vectors of
// length n(); flags are 0/1.
struct BatchScalars {
  std::vector<uint64_t> keys;
  std::vector<int32_t> actions;
  std::vector<float> rewards;
  std::vector<uint8_t> terminal;
  std::vector<uint8_t> truncated;
  std::vector<uint8_t> lap_finished;
  std::vector<float> importance_weights;
  std::vector<uint32_t> steps;            // agent step of s in its episode
  std::vector<uint32_t> bootstrap_steps;  // k >= 1
  // Transition.lap_left / next_lap_left; < 0 where the item had none.
  std::vector<float> lap_left;
  std::vector<float> next_lap_left;
  int n() const { return static_cast<int>(actions.size()); }
  void Resize(int n);
};

// Borrowed view of items [begin, begin + n) of a BatchScalars.
struct ScalarsView {
  const int32_t* actions = nullptr;
  const float* rewards = nullptr;
  const uint8_t* terminal = nullptr;
  const uint8_t* truncated = nullptr;
  const uint8_t* lap_finished = nullptr;
  const float* importance_weights = nullptr;
  const uint32_t* steps = nullptr;
  const uint32_t* bootstrap_steps = nullptr;  // null: all 1
  int n = 0;
};
// REQUIRES: 0 <= begin, begin + n <= scalars.n().
ScalarsView MakeView(const BatchScalars& scalars, int begin, int n);

// Greedy action per column: argmax_a values(a, i), lowest index on ties.
void ArgmaxPerColumn(const nn::ConstMatrixMapT<float>& values,
                     std::vector<int32_t>* argmax);

// y_i for Q. next_q_target: Q_target(s'_i, .). greedy: a*_i, or null to use
// argmax of next_q_target (plain DQN). targets gets n values.
void ComputeQTargets(const ScalarsView& batch, float gamma,
                     const nn::ConstMatrixMapT<float>& next_q_target,
                     const std::vector<int32_t>* greedy,
                     std::vector<float>* targets);

// The explained policy at s' for kSuccess targets.
struct ExplainedPolicy {
  const std::vector<int32_t>* greedy = nullptr;  // argmax_a Q(s'_i, a)
  float epsilon = 0;
  // Fraction of the frames left at s'_i (n values), or null.
  const float* next_time_left = nullptr;
};

// y_i for P. next_p_target: P_target(s'_i, .). policy is used (and must
// have greedy of size n) only in kSuccess mode.
void ComputePTargets(const ScalarsView& batch, PTargetMode mode, float gamma_p,
                     const nn::ConstMatrixMapT<float>& next_p_target,
                     const ExplainedPolicy& policy,
                     std::vector<float>* targets);

}  // namespace xgdrl::learner

#endif  // XGDRL_LEARNER_TARGETS_H_
