#include "explainer/ground_truth.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <functional>
#include <memory>
#include <optional>
#include <random>
#include <set>
#include <thread>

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
  const int actions = options.first_actions.empty()
                          ? options.state.num_actions
                          : static_cast<int>(options.first_actions.size());
  const int simulated = options.epsilon == 0 ? 1 : options.rollouts_per_action;
  return uint64_t(std::max(0, simulated)) * uint64_t(std::max(0, actions)) *
         uint64_t(std::max(0, per_rollout));
}

namespace {

// Greedy actions (first maximum of Q) of n states, n x input floats.
using GreedyFn = std::function<Status(const float* states, int n, int* out)>;

int FirstMax(const float* q, int num_actions) {
  int best = 0;
  for (int i = 1; i < num_actions; ++i) {
    if (q[i] > q[best]) best = i;
  }
  return best;
}

Status CheckRequest(const RestoredEpisode& start,
                    const GroundTruthOptions& options) {
  if (options.rollouts_per_action < 1) {
    return InvalidArgumentError("rollouts per action must be >= 1");
  }
  if (!(options.epsilon >= 0 && options.epsilon <= 1)) {
    return InvalidArgumentError("epsilon must be in [0, 1]");
  }
  if (options.horizon_steps < 0 || options.state.num_actions < 1) {
    return InvalidArgumentError("bad horizon or action count");
  }
  for (int a : options.first_actions) {
    if (a < 0 || a >= options.state.num_actions) {
      return InvalidArgumentError("first action " + std::to_string(a) +
                                  " out of range");
    }
  }
  const uint64_t cost = GroundTruthCost(options, start.remaining_agent_steps());
  if (cost > options.max_agent_steps) {
    return OutOfRangeError(
        std::to_string(options.rollouts_per_action) + " rollouts x " +
        std::to_string(options.first_actions.empty()
                           ? options.state.num_actions
                           : static_cast<int>(options.first_actions.size())) +
        " actions: up to " + std::to_string(cost) +
        " agent steps exceeds the budget of " +
        std::to_string(options.max_agent_steps) +
        "; use fewer rollouts or a horizon");
  }
  return Status::Ok();
}

// One env carrying one rollout at a time.
struct Slot {
  RestoredEpisode* start = nullptr;
  std::optional<agent::AgentEnv> agent;  // the protocol's counters
  std::mt19937_64 rng;
  int rollout = -1;  // a * K + k; -1: idle
  int action = 0;
  int steps = 0;
  double ret = 0;
};

struct RolloutEnd {
  bool finished = false;
  bool cut = false;
  int steps = 0;
  double ret = 0;
};

// The rollouts of one request, shared by the workers that run them: each
// takes the next index and writes only its own ends[rollout].
struct RolloutQueue {
  explicit RolloutQueue(const GroundTruthOptions& options)
      : first(options.first_actions) {
    if (first.empty()) {
      for (int a = 0; a < options.state.num_actions; ++a) first.push_back(a);
    }
    // Deterministic rollouts (epsilon 0) are simulated once per action.
    k_per_action = options.epsilon == 0 ? 1 : options.rollouts_per_action;
    total = k_per_action * static_cast<int>(first.size());
    ends.resize(total);
  }

  std::vector<int> first;  // first action of rollout r: first[r / k]
  int k_per_action = 1;
  int total = 0;
  std::atomic<int> next{0};
  // The first worker that failed (-1: none yet); the others then stop.
  std::atomic<int> first_failure{-1};
  std::vector<RolloutEnd> ends;
};

// Runs rollouts from `queue` in lockstep on `starts` until none is left.
Status RunLockstep(const std::vector<RestoredEpisode*>& starts,
                   const GreedyFn& greedy, const GroundTruthOptions& options,
                   RolloutQueue* queue) {
  const std::vector<int>& first = queue->first;
  const int k_per_action = queue->k_per_action;
  const int total = queue->total;
  const size_t input = starts[0]->env()->frames().size();
  std::vector<Slot> slots(std::min<size_t>(starts.size(), total));
  for (size_t i = 0; i < slots.size(); ++i) slots[i].start = starts[i];

  std::vector<RolloutEnd>& ends = queue->ends;
  size_t live = 0;
  auto begin_next = [&](Slot* s) -> Status {
    const int rollout = queue->next.fetch_add(1, std::memory_order_relaxed);
    if (rollout >= total) {
      s->rollout = -1;
      return Status::Ok();
    }
    XG_RETURN_IF_ERROR(s->start->Rewind());
    s->agent.emplace(s->start->agent_env());
    s->rollout = rollout;
    const int a = first[s->rollout / k_per_action];
    const int k = s->rollout % k_per_action;
    s->rng.seed(DeriveSeed(options.seed, {uint64_t(a), uint64_t(k)}));
    s->action = a;
    s->steps = 0;
    s->ret = 0;
    return Status::Ok();
  };
  for (Slot& s : slots) {
    XG_RETURN_IF_ERROR(begin_next(&s));
    if (s.rollout >= 0) ++live;
  }

  std::vector<float> states(slots.size() * input);
  std::vector<int> greedy_slots, greedy_actions;
  while (live > 0) {
    if (options.cancel != nullptr &&
        options.cancel->load(std::memory_order_relaxed)) {
      return CancelledError("ground truth cancelled (the explainer stops)");
    }
    if (queue->first_failure.load(std::memory_order_relaxed) >= 0) {
      return Status::Ok();  // discarded: the failure is the result
    }
    // Actions: epsilon draws per rollout, then one batch for the greedy.
    greedy_slots.clear();
    for (size_t i = 0; i < slots.size(); ++i) {
      Slot& s = slots[i];
      if (s.rollout < 0 || s.steps == 0) continue;
      const double u = static_cast<double>(s.rng() >> 11) * 0x1.0p-53;
      if (u < options.epsilon) {
        s.action = static_cast<int>(
            s.rng() % static_cast<uint64_t>(options.state.num_actions));
      } else {
        s.start->env()->frames().WriteFloat(states.data() +
                                            greedy_slots.size() * input);
        greedy_slots.push_back(static_cast<int>(i));
      }
    }
    if (!greedy_slots.empty()) {
      greedy_actions.resize(greedy_slots.size());
      XG_RETURN_IF_ERROR(greedy(states.data(),
                                static_cast<int>(greedy_slots.size()),
                                greedy_actions.data()));
      for (size_t j = 0; j < greedy_slots.size(); ++j) {
        slots[greedy_slots[j]].action = greedy_actions[j];
      }
    }
    // One agent step of every live rollout.
    for (Slot& s : slots) {
      if (s.rollout < 0) continue;
      XG_ASSIGN_OR_RETURN(agent::AgentStep step,
                          s.agent->StepDiscrete(s.action));
      ++s.steps;
      s.ret += step.reward;
      const bool cut = !step.done() && options.horizon_steps > 0 &&
                       s.steps >= options.horizon_steps;
      if (!step.done() && !cut) continue;
      ends[s.rollout] = {step.done() && step.lap_finished, cut, s.steps, s.ret};
      XG_RETURN_IF_ERROR(begin_next(&s));
      if (s.rollout < 0) --live;
    }
  }

  // Leave the envs where the caller found them.
  for (RestoredEpisode* start : starts) XG_RETURN_IF_ERROR(start->Rewind());
  return Status::Ok();
}

// Sums in rollout order, whatever order (and thread) the rollouts ended in.
GroundTruthResult Summarize(const RolloutQueue& queue,
                            const GroundTruthOptions& options) {
  GroundTruthResult result;
  const int k_per_action = queue.k_per_action;
  const int copies = options.rollouts_per_action / k_per_action;
  for (size_t i = 0; i < queue.first.size(); ++i) {
    ActionOutcome outcome;
    outcome.action = queue.first[i];
    for (int k = 0; k < k_per_action; ++k) {
      const RolloutEnd& e = queue.ends[i * k_per_action + k];
      result.agent_steps += e.steps;
      for (int c = 0; c < copies; ++c) {
        ++outcome.rollouts;
        outcome.lap_finished += e.finished ? 1 : 0;
        outcome.cut_by_horizon += e.cut ? 1 : 0;
        outcome.sum_return += e.ret;
        outcome.sum_steps += e.steps;
      }
    }
    result.actions.push_back(outcome);
  }
  return result;
}

Status CheckNetwork(const RestoredEpisode& start, const nn::Network* q,
                    const GroundTruthOptions& options) {
  if (q == nullptr) return FailedPreconditionError("no Q-network weights yet");
  const int64_t input = static_cast<int64_t>(start.env()->frames().size());
  const nn::NetConfig& c = q->config();
  if (input != options.state.input_size() ||
      c.in_channels != options.state.frame_stack ||
      c.in_size != options.state.frame_size ||
      c.num_actions != options.state.num_actions) {
    return InvalidArgumentError(
        "the Q-network " + c.ToString() + " does not fit the env's " +
        std::to_string(input) + "-float states or states of " +
        options.state.ToString());
  }
  return Status::Ok();
}

GreedyFn BatchGreedy(nn::Network* q, std::vector<nn::Network*> members,
                     int num_actions) {
  auto mean = std::make_shared<std::vector<float>>();
  return [q, members, num_actions, mean](const float* states, int n, int* out) {
    // num_actions x n, one column per state.
    const nn::ConstMatrixMapT<float> values = q->Forward(states, n);
    const float* best = values.data();
    if (!members.empty()) {  // the mean, summed in LocalPolicy::Q's order
      mean->assign(values.data(), values.data() + values.size());
      for (nn::Network* member : members) {
        const nn::ConstMatrixMapT<float> m = member->Forward(states, n);
        for (int64_t i = 0; i < m.size(); ++i) (*mean)[i] += m.data()[i];
      }
      const float count = static_cast<float>(1 + members.size());
      for (float& v : *mean) v /= count;
      best = mean->data();
    }
    for (int j = 0; j < n; ++j) {
      out[j] = FirstMax(best + int64_t{j} * num_actions, num_actions);
    }
    return Status::Ok();
  };
}

}  // namespace

StatusOr<GroundTruthResult> RunGroundTruth(RestoredEpisode* start,
                                           agent::LocalPolicy* policy,
                                           const GroundTruthOptions& options) {
  XG_RETURN_IF_ERROR(CheckRequest(*start, options));
  if (!policy->has_q()) {
    return FailedPreconditionError("no Q-network weights yet");
  }
  const size_t input = start->env()->frames().size();
  GreedyFn greedy = [policy, input](const float* states, int n, int* out) {
    for (int j = 0; j < n; ++j) {
      out[j] = agent::ArgMax(policy->Q(states + j * input));
    }
    return Status::Ok();
  };
  RolloutQueue queue(options);
  XG_RETURN_IF_ERROR(RunLockstep({start}, greedy, options, &queue));
  return Summarize(queue, options);
}

StatusOr<GroundTruthResult> RunGroundTruthLockstep(
    const std::vector<RestoredEpisode*>& starts, nn::Network* q,
    const GroundTruthOptions& options) {
  return RunGroundTruthParallel({RolloutWorker{starts, q, {}}}, options);
}

StatusOr<GroundTruthResult> RunGroundTruthParallel(
    const std::vector<RolloutWorker>& workers,
    const GroundTruthOptions& options) {
  if (workers.empty()) return InvalidArgumentError("no rollout workers");
  for (const RolloutWorker& w : workers) {
    if (w.starts.empty()) return InvalidArgumentError("no rollout envs");
  }
  XG_RETURN_IF_ERROR(CheckRequest(*workers[0].starts[0], options));
  for (size_t i = 0; i < workers.size(); ++i) {
    XG_RETURN_IF_ERROR(
        CheckNetwork(*workers[i].starts[0], workers[i].q, options));
    for (const nn::Network* member : workers[i].members) {
      XG_RETURN_IF_ERROR(CheckNetwork(*workers[i].starts[0], member, options));
    }
  }
  std::set<const nn::Network*> networks;  // every worker owns its own
  size_t network_count = 0;
  for (const RolloutWorker& w : workers) {
    networks.insert(w.q);
    networks.insert(w.members.begin(), w.members.end());
    network_count += 1 + w.members.size();
  }
  if (networks.size() != network_count) {
    return InvalidArgumentError(
        "ground-truth workers share a Q-network (each needs its own)");
  }
  RolloutQueue queue(options);
  const int num_actions = options.state.num_actions;
  std::vector<Status> status(workers.size());
  auto run = [&](size_t i) {
    status[i] =
        RunLockstep(workers[i].starts,
                    BatchGreedy(workers[i].q, workers[i].members, num_actions),
                    options, &queue);
    int none = -1;
    if (!status[i].ok()) {
      queue.first_failure.compare_exchange_strong(none, static_cast<int>(i));
    }
  };
  std::vector<std::thread> threads;
  for (size_t i = 1; i < workers.size(); ++i) threads.emplace_back(run, i);
  run(0);
  for (std::thread& t : threads) t.join();
  const int failed = queue.first_failure.load();
  if (failed >= 0) return status[failed];
  return Summarize(queue, options);
}

}  // namespace xgdrl::explainer
