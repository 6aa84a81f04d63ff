// EpisodeWorker: answers the explainer's requests that replay an episode:
// explanations of snapshot states and all ground truth (Monte-Carlo
// rollouts of each action, explainer/ground_truth.h). It owns what that
// takes, created on first use and kept: the env that replays the episode
// (and its state renderer), a copy of the policy's networks at the job's
// weights, the rollouts' extra envs and, per ground-truth thread, a batch
// copy of the Q-network.
//
// Ground truth can take minutes; Answer checks `cancel` between rollout
// steps and returns a CANCELLED error reply once it is set, so a shutdown
// never waits for a run to finish.
//
// Not thread-safe: one thread (the service's worker) calls Answer.
#ifndef XGDRL_EXPLAINER_EPISODE_WORKER_H_
#define XGDRL_EXPLAINER_EPISODE_WORKER_H_

#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "agent/policy.h"
#include "env/car_racing_env.h"
#include "explainer/explainer_core.h"
#include "nn/network.h"
#include "proto/explain.pb.h"
#include "proto/wire.pb.h"

namespace xgdrl::explainer {

class EpisodeWorker {
 public:
  // The core is borrowed and must outlive the worker.
  explicit EpisodeWorker(ExplainerCore* core);

  // The reply to `job`: an explanation or a ground-truth reply, else an
  // ErrorReply (bad snapshot, weights that do not fit, CANCELLED when
  // *cancel was set during the run).
  proto::ExplainEnvelope Answer(const EpisodeJob& job,
                                const std::atomic<bool>* cancel);

 private:
  StatusOr<proto::ExplainEnvelope> Run(const EpisodeJob& job,
                                       const std::atomic<bool>* cancel);
  // The batch Q-networks at the policy's version, one set per ground-truth
  // thread (parsed once per version): the Q-network, then the members of
  // its Q ensemble if the weights carry one.
  StatusOr<std::vector<std::vector<nn::Network*>>> BatchQ(
      const proto::WeightsUpdate& weights, size_t copies);

  ExplainerCore* core_;
  agent::LocalPolicy policy_;
  std::unique_ptr<env::CarRacingEnv> env_;
  std::vector<std::unique_ptr<env::CarRacingEnv>> rollout_envs_;
  std::vector<std::unique_ptr<nn::Network>> batch_q_;
  uint64_t batch_q_version_ = 0;
  size_t batch_q_per_copy_ = 1;  // networks per copy in batch_q_
};

}  // namespace xgdrl::explainer

#endif  // XGDRL_EXPLAINER_EPISODE_WORKER_H_
