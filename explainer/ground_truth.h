// Monte-Carlo ground truth of the probability of finishing the lap: K
// rollouts per action from a restored episode state under the explained
// policy (epsilon-greedy on the Q-network, epsilon included), counting the
// rollouts whose episode ends with lap_finished.
//
// Determinism contract (tests rely on it): rollout k of first action a uses
// std::mt19937_64 rng(DeriveSeed(seed, {a, k})). Its first agent step takes
// a; every later step draws u = (rng() >> 11) * 2^-53 and, if u < epsilon,
// takes rng() % num_actions, else argmax Q of the current state (the first
// maximum). Epsilon stays fixed within a rollout. A rollout ends when the
// episode ends (AgentEnv rules: off the playfield, lap finished, max_frames,
// PAPER early ends) or after horizon_steps agent steps (then it counts as
// not finished, in cut_by_horizon). Rollouts render only the frame the
// policy needs per agent step (FrameSkipEnv renders the last repeat).
//
// Rollout r = a * K + k is a pure function of (seed, a, k), the start state
// and the network: results are identical whatever the number of envs the
// rollouts share, and sums are taken in rollout order. This relies on a
// state's Q-values not depending on the batch it is evaluated in
// (nn::Network's convolutions run per sample; tests/explainer compares
// lockstep and batch-1 results bitwise).
//
// Lockstep (RunGroundTruthLockstep): W restored envs each carry one rollout;
// every agent step evaluates Q for all live rollouts that act greedily in
// one batched Forward, then steps every env; a finished rollout's env
// rewinds (RestoredEpisode::Rewind: a physics-only rebuild and replay of
// the snapshot's log, no rendering) and takes the next pending rollout. Memory:
// W envs (each with its renderer) plus W states of input floats.
//
// Subsets: with first_actions set, only those first actions are scored (in
// that order; each with the same rollouts as in a full request). With
// epsilon 0 the policy and the env are deterministic, so the K rollouts of
// an action are identical: one is simulated and counted K times (the
// result equals the full run's; a test checks it).
//
// Cost bound: K * actions * min(horizon, remaining agent steps) must
// not exceed max_agent_steps, or the request is refused up front
// (OutOfRange) before any work.
//
// Threads (RunGroundTruthParallel): each worker is a thread with its own
// envs and its own Q-network copy, taking the next pending rollout from a
// shared counter. Since a rollout is a pure function of its index, and the
// sums are taken in rollout order afterwards, the result is bitwise that of
// one thread.
//
// The 95% Wilson score interval is reported with each empirical
// probability. Not thread-safe (uses the borrowed envs and networks).
#ifndef XGDRL_EXPLAINER_GROUND_TRUTH_H_
#define XGDRL_EXPLAINER_GROUND_TRUTH_H_

#include <atomic>
#include <cstdint>
#include <vector>

#include "agent/policy.h"
#include "common/state_spec.h"
#include "common/status.h"
#include "explainer/episode_restore.h"
#include "nn/network.h"

namespace xgdrl::explainer {

struct GroundTruthOptions {
  int rollouts_per_action = 16;  // K >= 1
  uint64_t seed = 0;
  double epsilon = 0;                 // in [0, 1]
  int horizon_steps = 0;              // 0: until the episode ends
  uint64_t max_agent_steps = 300000;  // see ExplainerSettings
  StateSpec state;                    // of the start states and the policy
  std::vector<int> first_actions;     // empty: every action
  // Checked before every lockstep agent step: once it reads true the run
  // stops with Cancelled (null: never). Borrowed.
  const std::atomic<bool>* cancel = nullptr;
};

struct ActionOutcome {
  int action = 0;
  int rollouts = 0;
  int lap_finished = 0;
  int cut_by_horizon = 0;
  double sum_return = 0;
  int64_t sum_steps = 0;
};

struct GroundTruthResult {
  // By action index, or in first_actions order when that is set.
  std::vector<ActionOutcome> actions;
  uint64_t agent_steps = 0;  // simulated in total
};

struct WilsonInterval {
  double low = 0;
  double high = 1;
};

// Wilson score interval for `successes` of `n` at normal quantile z
// (1.959964 for 95%). n == 0 gives [0, 1].
WilsonInterval Wilson(int successes, int n, double z = 1.959963984540054);

// Worst-case agent steps of a request (the number the budget bounds).
uint64_t GroundTruthCost(const GroundTruthOptions& options,
                         int remaining_agent_steps);

// All K rollouts of every action, one at a time on start's env (batch-1
// inference). InvalidArgument for bad options, OutOfRange over budget,
// FailedPrecondition without a Q-network, Cancelled once options.cancel is
// set. After an error (Cancelled included) the envs are wherever the
// rollouts left them: restore the snapshot again before reusing them.
StatusOr<GroundTruthResult> RunGroundTruth(RestoredEpisode* start,
                                           agent::LocalPolicy* policy,
                                           const GroundTruthOptions& options);

// The same rollouts (the same result, bitwise) in lockstep on the envs of
// `starts`: each entry is the same snapshot restored on its own env (see
// RestoredEpisode::Restore); q is the policy's Q-network (num_actions
// outputs, borrowed; its thread pool, if any, splits each batch). Leaves
// every env at the start state. Same errors as RunGroundTruth;
// InvalidArgument for no starts or a network of the wrong shape.
StatusOr<GroundTruthResult> RunGroundTruthLockstep(
    const std::vector<RestoredEpisode*>& starts, nn::Network* q,
    const GroundTruthOptions& options);

// One thread's share of a parallel run: its restored envs (the same
// snapshot as every other worker's) and its own Q-network (borrowed; no
// two workers may share one, nor one env). With members (a Q ensemble, as
// agent::LocalPolicy holds one), the greedy action is the argmax of the
// mean of q's and the members' Q-values, computed as LocalPolicy::Q does;
// the members are borrowed and the worker's own too.
struct RolloutWorker {
  std::vector<RestoredEpisode*> starts;
  nn::Network* q = nullptr;
  std::vector<nn::Network*> members;
};

// The same rollouts (the same result, bitwise) on one thread per worker;
// worker 0 runs on the calling thread. Errors as RunGroundTruthLockstep:
// the first worker's failure is returned once every thread has stopped.
StatusOr<GroundTruthResult> RunGroundTruthParallel(
    const std::vector<RolloutWorker>& workers,
    const GroundTruthOptions& options);

}  // namespace xgdrl::explainer

#endif  // XGDRL_EXPLAINER_GROUND_TRUTH_H_
