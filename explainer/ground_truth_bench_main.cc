// xgdrl-ground-truth-bench: speed and memory of the Monte-Carlo ground truth.
// Restores a snapshot --start-steps agent steps into an episode (gas, then
// alternating steering) under --config's env, with a seeded paper-shaped
// Q-network or a trained one (--checkpoint, whose recorded config then
// gives the env and the state), and runs the K x actions rollouts one at a
// time (RunGroundTruth, batch-1 inference: --mode sequential) and/or on
// threads (RunGroundTruthParallel: --mode lockstep, once per --workers
// count, each worker with --envs envs in lockstep). Prints seconds,
// rollouts/s, agent steps/s, the resident memory each env adds, and whether
// every run gave the same result.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "agent/agent_env.h"
#include "agent/policy.h"
#include "common/flags.h"
#include "common/tool_main.h"
#include "env/car_racing_env.h"
#include "eval/checkpoint_weights.h"
#include "explainer/episode_restore.h"
#include "explainer/ground_truth.h"
#include "nn/io/proto_convert.h"
#include "nn/net_config.h"
#include "nn/network.h"
#include "nn/thread_pool.h"
#include "transport/config_loader.h"

namespace xgdrl::explainer {
namespace {

using Clock = std::chrono::steady_clock;

double ResidentMiB() {
  std::ifstream statm("/proc/self/statm");
  long pages = 0, resident = 0;
  statm >> pages >> resident;
  return double(resident) * sysconf(_SC_PAGESIZE) / (1 << 20);
}

void Print(const char* mode, const GroundTruthResult& r, int workers, int envs,
           double seconds) {
  int rollouts = 0, finished = 0;
  for (const ActionOutcome& o : r.actions) {
    rollouts += o.rollouts;
    finished += o.lap_finished;
  }
  std::printf(
      "%-10s threads %2d x envs %2d  %5d rollouts  %8llu agent steps  %7.1f s  "
      "%7.2f rollouts/s  %7.0f agent steps/s  (%d laps)\n",
      mode, workers, envs, rollouts,
      static_cast<unsigned long long>(r.agent_steps), seconds,
      rollouts / seconds, r.agent_steps / seconds, finished);
}

bool Same(const GroundTruthResult& a, const GroundTruthResult& b) {
  if (a.agent_steps != b.agent_steps || a.actions.size() != b.actions.size())
    return false;
  for (size_t i = 0; i < a.actions.size(); ++i) {
    const ActionOutcome &x = a.actions[i], &y = b.actions[i];
    if (x.lap_finished != y.lap_finished || x.sum_steps != y.sum_steps ||
        x.sum_return != y.sum_return || x.cut_by_horizon != y.cut_by_horizon)
      return false;
  }
  return true;
}

// "1,2" -> {1, 2}; InvalidArgument for anything but positive integers.
StatusOr<std::vector<int>> ParseCounts(const std::string& list,
                                       const std::string& flag) {
  std::vector<int> out;
  std::stringstream in(list);
  for (std::string item; std::getline(in, item, ',');) {
    char* end = nullptr;
    const long v = std::strtol(item.c_str(), &end, 10);
    if (item.empty() || *end != '\0' || v < 1 || v > 64) {
      return InvalidArgumentError(flag + ": '" + item +
                                  "' is not a count in 1..64");
    }
    out.push_back(static_cast<int>(v));
  }
  if (out.empty()) return InvalidArgumentError(flag + " is empty");
  return out;
}

Status Main(int argc, char** argv) {
  FlagSet flags("xgdrl-ground-truth-bench",
                "Monte-Carlo ground truth: sequential and threaded speed.");
  int64_t rollouts = 64, start_steps = 50, envs = 1, horizon = 0, seed = 1,
          track_seed = 0, threads = 1;
  double epsilon = 0.05;
  std::string mode = "lockstep", workers_list = "1,2", checkpoint,
              config_path = "orchestration/configs/paper.textproto";
  flags.AddInt("rollouts", &rollouts, "K, rollouts per action");
  flags.AddInt("start-steps", &start_steps, "agent steps of the snapshot");
  flags.AddInt("envs", &envs, "lockstep envs per worker (one rollout each)");
  flags.AddString("workers", &workers_list,
                  "lockstep: rollout threads to time, comma-separated");
  flags.AddInt("horizon", &horizon, "agent steps per rollout (0: to the end)");
  flags.AddInt("seed", &seed, "rollout and network seed");
  flags.AddInt("track-seed", &track_seed, "track of the snapshot");
  flags.AddInt("threads", &threads,
               "lockstep: threads of each batched Forward");
  flags.AddDouble("epsilon", &epsilon, "epsilon of the explained policy");
  flags.AddString("mode", &mode, "lockstep, sequential or both");
  flags.AddString("config", &config_path,
                  "run config (its env section), without --checkpoint");
  flags.AddString("checkpoint", &checkpoint,
                  "learner checkpoint: its Q-network and recorded config");
  XG_RETURN_IF_ERROR(flags.Parse(argc, argv));
  if (flags.help_requested()) {
    std::cout << flags.Usage();
    return Status::Ok();
  }
  if (mode != "lockstep" && mode != "sequential" && mode != "both") {
    return InvalidArgumentError("--mode must be lockstep, sequential or both");
  }
  if (rollouts < 1 || envs < 1 || threads < 1 || start_steps < 0) {
    return InvalidArgumentError(
        "--rollouts, --envs, --threads >= 1, --start-steps >= 0");
  }
  XG_ASSIGN_OR_RETURN(const std::vector<int> worker_counts,
                      ParseCounts(workers_list, "--workers"));
  proto::RunConfig config;
  proto::WeightsUpdate update;
  if (!checkpoint.empty()) {
    XG_ASSIGN_OR_RETURN(config, eval::ToolRunConfig({}, checkpoint));
    XG_ASSIGN_OR_RETURN(eval::CheckpointWeights w,
                        eval::LoadCheckpointWeights(config, checkpoint));
    update = std::move(w.weights);
  } else {
    XG_ASSIGN_OR_RETURN(config, transport::LoadRunConfigFile(config_path));
  }
  XG_RETURN_IF_ERROR(transport::ValidateEnvConfig(config));
  const StateSpec spec = transport::StateSpecOf(config);
  proto::EpisodeSnapshot snapshot;
  snapshot.set_track_seed(static_cast<uint64_t>(track_seed));
  for (int i = 0; i < start_steps; ++i) {
    snapshot.add_actions(i < 40 ? 4 : (i % 2 ? 3 : 5));
  }
  *snapshot.mutable_env() = config.env();

  if (checkpoint.empty()) {
    nn::NetConfig q_config = nn::PaperQConfig();  // sized for the state
    q_config.in_channels = spec.frame_stack;
    q_config.in_size = spec.frame_size;
    q_config.num_actions = spec.num_actions;
    XG_ASSIGN_OR_RETURN(auto q, nn::Network::Create(q_config, seed));
    update.set_version(1);
    update.set_network(nn::WeightsToProto(*q).SerializeAsString());
  }
  agent::LocalPolicy policy(spec);
  XG_RETURN_IF_ERROR(policy.Install(update).status());
  // The Q-network, then the members of its Q ensemble (if the checkpoint
  // holds one): each lockstep worker gets its own copy of every one.
  std::vector<proto::NnWeights> q_weights(1 + update.q_ensemble_size());
  for (size_t k = 0; k < q_weights.size(); ++k) {
    if (!q_weights[k].ParseFromString(
            k == 0 ? update.network()
                   : update.q_ensemble(static_cast<int>(k - 1)))) {
      return DataLossError("the Q-network weights do not parse");
    }
  }

  SnapshotLimits limits;
  limits.state = spec;
  GroundTruthOptions options;
  options.state = spec;
  options.rollouts_per_action = static_cast<int>(rollouts);
  options.seed = static_cast<uint64_t>(seed);
  options.epsilon = epsilon;
  options.horizon_steps = static_cast<int>(horizon);
  options.max_agent_steps = ~uint64_t{0};

  const double rss0 = ResidentMiB();
  std::vector<std::unique_ptr<env::CarRacingEnv>> env_pool;
  std::vector<RestoredEpisode> restored;
  int max_workers = 1;
  for (int w : worker_counts) max_workers = std::max(max_workers, w);
  const int n_envs =
      mode == "sequential" ? 1 : max_workers * static_cast<int>(envs);
  restored.reserve(n_envs);
  const auto restore_begin = Clock::now();
  for (int i = 0; i < n_envs; ++i) {
    XG_ASSIGN_OR_RETURN(auto env, agent::CreateEnv(spec));
    XG_ASSIGN_OR_RETURN(RestoredEpisode r,
                        RestoredEpisode::Restore(snapshot, limits, env.get()));
    env_pool.push_back(std::move(env));
    restored.push_back(std::move(r));
  }
  const double restore_s =
      std::chrono::duration<double>(Clock::now() - restore_begin).count();
  std::printf(
      "state: track %lld, %d agent steps in, %d agent steps left; K = %lld, "
      "epsilon %.3g; worst case %llu agent steps; %s net, %s states\n",
      static_cast<long long>(track_seed), restored[0].agent_steps(),
      restored[0].remaining_agent_steps(), static_cast<long long>(rollouts),
      epsilon,
      static_cast<unsigned long long>(
          GroundTruthCost(options, restored[0].remaining_agent_steps())),
      checkpoint.empty() ? "an untrained" : "the checkpoint's",
      spec.state_backend.c_str());
  std::printf(
      "%d envs: +%.1f MiB resident (%.1f MiB each), restored in %.2f s\n",
      n_envs, ResidentMiB() - rss0, (ResidentMiB() - rss0) / n_envs, restore_s);

  std::vector<GroundTruthResult> results;
  if (mode != "lockstep") {
    const auto t0 = Clock::now();
    XG_ASSIGN_OR_RETURN(GroundTruthResult sequential,
                        RunGroundTruth(&restored[0], &policy, options));
    Print("sequential", sequential, 1, 1,
          std::chrono::duration<double>(Clock::now() - t0).count());
    results.push_back(std::move(sequential));
  }
  if (mode != "sequential") {
    // nets[t * q_weights.size() + k]: worker t's copy of network k.
    std::vector<std::unique_ptr<nn::Network>> nets;
    std::vector<std::unique_ptr<nn::ThreadPool>> pools;
    for (int t = 0; t < max_workers; ++t) {
      if (threads > 1) {
        pools.push_back(
            std::make_unique<nn::ThreadPool>(static_cast<int>(threads)));
      }
      for (const proto::NnWeights& weights : q_weights) {
        XG_ASSIGN_OR_RETURN(auto net, nn::NetworkFromProto(weights));
        if (threads > 1) net->set_thread_pool(pools.back().get());
        nets.push_back(std::move(net));
      }
    }
    for (int count : worker_counts) {
      std::vector<RolloutWorker> workers(count);
      for (int t = 0; t < count; ++t) {
        for (int e = 0; e < envs; ++e) {
          workers[t].starts.push_back(&restored[t * envs + e]);
        }
        const size_t first = t * q_weights.size();
        workers[t].q = nets[first].get();
        for (size_t k = 1; k < q_weights.size(); ++k) {
          workers[t].members.push_back(nets[first + k].get());
        }
      }
      const auto t0 = Clock::now();
      XG_ASSIGN_OR_RETURN(GroundTruthResult r,
                          RunGroundTruthParallel(workers, options));
      Print("lockstep", r, count, static_cast<int>(envs),
            std::chrono::duration<double>(Clock::now() - t0).count());
      results.push_back(std::move(r));
    }
    for (auto& net : nets) net->set_thread_pool(nullptr);
  }
  if (results.size() > 1) {
    bool same = true;
    for (const GroundTruthResult& r : results)
      same = same && Same(results[0], r);
    std::printf("same result in every run: %s\n", same ? "yes" : "NO");
  }
  std::printf("resident at the end: %.1f MiB\n", ResidentMiB());
  return Status::Ok();
}

}  // namespace
}  // namespace xgdrl::explainer

int main(int argc, char** argv) {
  return xgdrl::RunToolMain("xgdrl-ground-truth-bench",
                            [&] { return xgdrl::explainer::Main(argc, argv); });
}
