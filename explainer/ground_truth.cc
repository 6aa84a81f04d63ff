#include "explainer/ground_truth.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "common/seed.h"
#include "env/action.h"

namespace xgdrl::explainer {

WilsonInterval Wilson(int successes, int n, double z) {
  if (n <= 0) return {};
  const double p = static_cast<double>(successes) / n;
  const double z2 = z * z;
  const double denom = 1 + z2 / n;
  const double center = (p + z2 / (2.0 * n)) / denom;
  const double half =
      z / denom * std::sqrt(p * (1 - p) / n + z2 / (4.0 * n * n));
  return {std::max(0.0, center - half), std::min(1.0, center + half)};
}

uint64_t GroundTruthCost(const GroundTruthOptions& options,
                         int remaining_agent_steps) {
  int per_rollout = remaining_agent_steps;
  if (options.horizon_steps > 0) {
    per_rollout = std::min(per_rollout, options.horizon_steps);
  }
  return uint64_t(std::max(0, options.rollouts_per_action)) *
         uint64_t(std::max(0, options.num_actions)) *
         uint64_t(std::max(0, per_rollout));
}

Status RunRollout(RestoredEpisode* start, actor::LocalPolicy* policy,
                  int first_action, uint64_t rollout_seed, double epsilon,
                  int horizon_steps, int num_actions, bool* finished,
                  int* steps, double* ret, bool* cut) {
  XG_RETURN_IF_ERROR(start->Rewind());
  actor::AgentEnv agent = start->agent_env();  // the protocol's counters
  env::CarRacingEnv* env = start->env();
  std::mt19937_64 rng(rollout_seed);
  std::vector<float> state(env->frames().size());
  *finished = false;
  *cut = false;
  *steps = 0;
  *ret = 0;
  int action = first_action;
  for (;;) {
    if (*steps > 0) {
      const double u = static_cast<double>(rng() >> 11) * 0x1.0p-53;
      if (u < epsilon) {
        action = static_cast<int>(rng() % static_cast<uint64_t>(num_actions));
      } else {
        env->frames().WriteFloat(state.data());
        action = actor::ArgMax(policy->Q(state.data()));
      }
    }
    XG_ASSIGN_OR_RETURN(env::Action a, env::DiscreteAction(action));
    XG_ASSIGN_OR_RETURN(actor::AgentStep step, agent.Step(a));
    ++*steps;
    *ret += step.reward;
    if (step.done()) {
      *finished = step.lap_finished;
      return Status::Ok();
    }
    if (horizon_steps > 0 && *steps >= horizon_steps) {
      *cut = true;
      return Status::Ok();
    }
  }
}

StatusOr<GroundTruthResult> RunGroundTruth(RestoredEpisode* start,
                                           actor::LocalPolicy* policy,
                                           const GroundTruthOptions& options) {
  if (options.rollouts_per_action < 1) {
    return InvalidArgumentError("rollouts per action must be >= 1");
  }
  if (!(options.epsilon >= 0 && options.epsilon <= 1)) {
    return InvalidArgumentError("epsilon must be in [0, 1]");
  }
  if (options.horizon_steps < 0 || options.num_actions < 1) {
    return InvalidArgumentError("bad horizon or action count");
  }
  if (!policy->has_q()) {
    return FailedPreconditionError("no Q-network weights yet");
  }
  const uint64_t cost =
      GroundTruthCost(options, start->remaining_agent_steps());
  if (cost > options.max_agent_steps) {
    return OutOfRangeError(
        std::to_string(options.rollouts_per_action) + " rollouts x " +
        std::to_string(options.num_actions) + " actions x up to " +
        std::to_string(cost / (uint64_t(options.rollouts_per_action) *
                               options.num_actions)) +
        " agent steps = " + std::to_string(cost) +
        " agent steps exceeds the budget of " +
        std::to_string(options.max_agent_steps) +
        "; use fewer rollouts or a horizon");
  }
  GroundTruthResult result;
  for (int a = 0; a < options.num_actions; ++a) {
    ActionOutcome outcome;
    outcome.action = a;
    for (int k = 0; k < options.rollouts_per_action; ++k) {
      bool finished = false, cut = false;
      int steps = 0;
      double ret = 0;
      XG_RETURN_IF_ERROR(
          RunRollout(start, policy, a,
                     DeriveSeed(options.seed, {uint64_t(a), uint64_t(k)}),
                     options.epsilon, options.horizon_steps,
                     options.num_actions, &finished, &steps, &ret, &cut));
      ++outcome.rollouts;
      outcome.lap_finished += finished ? 1 : 0;
      outcome.cut_by_horizon += cut ? 1 : 0;
      outcome.sum_return += ret;
      outcome.sum_steps += steps;
      result.agent_steps += steps;
    }
    result.actions.push_back(outcome);
  }
  // Leave the env where the caller found it.
  XG_RETURN_IF_ERROR(start->Rewind());
  return result;
}

}  // namespace xgdrl::explainer
