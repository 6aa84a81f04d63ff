#include "explainer/episode_worker.h"

#include <algorithm>
#include <chrono>
#include <string>
#include <utility>

#include "agent/agent_env.h"
#include "env/env_wrappers.h"
#include "explainer/episode_restore.h"
#include "explainer/ground_truth.h"
#include "explainer/state_input.h"
#include "monitoring/explain_wire.h"
#include "nn/io/proto_convert.h"
#include "proto/nn.pb.h"

namespace xgdrl::explainer {

EpisodeWorker::EpisodeWorker(ExplainerCore* core)
    : core_(core), policy_(core->settings().state) {}

proto::ExplainEnvelope EpisodeWorker::Answer(const EpisodeJob& job,
                                             const std::atomic<bool>* cancel) {
  StatusOr<proto::ExplainEnvelope> reply = Run(job, cancel);
  if (!reply.ok())
    return monitoring::MakeExplainError(job.request_id, reply.status());
  return std::move(reply).value();
}

StatusOr<std::vector<std::vector<nn::Network*>>> EpisodeWorker::BatchQ(
    const proto::WeightsUpdate& weights, size_t copies) {
  const size_t per_copy = 1 + static_cast<size_t>(weights.q_ensemble_size());
  if (batch_q_version_ != policy_.version() || batch_q_per_copy_ != per_copy) {
    batch_q_.clear();
  }
  if (batch_q_.size() < copies * per_copy) {
    std::vector<proto::NnWeights> nets(per_copy);
    for (size_t k = 0; k < per_copy; ++k) {
      const std::string& bytes =
          k == 0 ? weights.network()
                 : weights.q_ensemble(static_cast<int>(k - 1));
      if (!nets[k].ParseFromString(bytes)) {
        return DataLossError("WeightsUpdate: a Q-network is not an NnWeights");
      }
    }
    while (batch_q_.size() < copies * per_copy) {
      StatusOr<std::unique_ptr<nn::Network>> net =
          nn::NetworkFromProto(nets[batch_q_.size() % per_copy]);
      if (!net.ok()) return net.status().WithContext("Q-network");
      batch_q_.push_back(std::move(net).value());
    }
    batch_q_version_ = policy_.version();
    batch_q_per_copy_ = per_copy;
  }
  std::vector<std::vector<nn::Network*>> out(copies);
  for (size_t i = 0; i < copies; ++i) {
    for (size_t k = 0; k < per_copy; ++k) {
      out[i].push_back(batch_q_[i * per_copy + k].get());
    }
  }
  return out;
}

StatusOr<proto::ExplainEnvelope> EpisodeWorker::Run(
    const EpisodeJob& job, const std::atomic<bool>* cancel) {
  const ExplainerSettings& settings = core_->settings();
  if (env_ == nullptr) {
    XG_ASSIGN_OR_RETURN(env_, agent::CreateEnv(settings.state));
  }
  if (job.weights == nullptr) {
    return FailedPreconditionError("no weights for the job");
  }
  XG_RETURN_IF_ERROR(policy_.Install(*job.weights).status());

  const bool ground_truth =
      job.request.body_case() == proto::ExplainEnvelope::kGroundTruthRequest;
  const proto::StateSource& source =
      ground_truth ? job.request.ground_truth_request().state()
                   : job.request.explain_request().state();
  const proto::EpisodeSnapshot& snapshot =
      job.actor.has_value() ? job.actor->snapshot() : source.snapshot();
  const std::string what =
      job.actor.has_value()
          ? "actor " + std::to_string(job.actor->actor_id()) + "'s episode " +
                std::to_string(job.actor->episode())
          : std::string("the snapshot's episode");
  SnapshotLimits limits;
  limits.state = settings.state;
  limits.track_dir = settings.track_dir;
  StatusOr<RestoredEpisode> restored =
      RestoredEpisode::Restore(snapshot, limits, env_.get());
  if (!restored.ok()) return restored.status().WithContext("snapshot");

  const uint32_t step = static_cast<uint32_t>(restored->agent_steps());
  XG_ASSIGN_OR_RETURN(GoalReward goal,
                      core_->Goal(true, restored->running_return(),
                                  what + " at step " + std::to_string(step)));
  StateFacts facts;
  facts.agent_step = step;
  facts.episode_env = snapshot.has_env() ? &snapshot.env() : nullptr;
  facts.tiles_left_behind = env::TilesLeftBehind(env_->sim());
  facts.lap_left = env::LapLeftFraction(env_->sim());
  proto::StateInfo info;
  if (job.actor.has_value()) {
    info = ActorStateInfo(*job.actor);
  } else {
    info.set_source("snapshot");
  }
  info.set_step(step);  // of the restored state

  proto::ExplainEnvelope reply;
  reply.set_request_id(job.request_id);
  if (!ground_truth) {
    const proto::ExplainRequest& r = job.request.explain_request();
    XG_ASSIGN_OR_RETURN(
        proto::Explanation e,
        core_->ExplainState(&policy_, restored->pixels(), facts, r.question(),
                            OptionalAction(r), goal));
    *e.mutable_state() = info;
    if (r.include_frames()) {
      XG_RETURN_IF_ERROR(
          AppendPngFrames(restored->pixels(), settings.state.frame_stack,
                          settings.state.frame_size, e.mutable_frames()));
    }
    *reply.mutable_explanation() = std::move(e);
    return reply;
  }

  const proto::GroundTruthRequest& r = job.request.ground_truth_request();
  GroundTruthOptions options;
  options.rollouts_per_action = static_cast<int>(r.rollouts_per_action());
  options.seed = r.seed();
  options.epsilon = r.has_epsilon()
                        ? r.epsilon()
                        : (job.actor.has_value() ? job.actor->epsilon() : 0.0);
  options.horizon_steps = static_cast<int>(r.horizon_steps());
  options.max_agent_steps = settings.max_rollout_agent_steps;
  options.state = settings.state;
  options.cancel = cancel;
  XG_ASSIGN_OR_RETURN(proto::Explanation e,
                      core_->ExplainState(&policy_, restored->pixels(), facts,
                                          proto::WHY, std::nullopt, goal));
  *e.mutable_state() = info;
  const auto start = std::chrono::steady_clock::now();
  // Threads x envs, one env per concurrent rollout, each restored from the
  // same snapshot (a Box2D world cannot be copied).
  const size_t rollouts =
      size_t{r.rollouts_per_action()} * settings.state.num_actions;
  const size_t threads =
      std::max<size_t>(1, std::min(settings.ground_truth_threads, rollouts));
  const size_t width = std::max<size_t>(
      1, std::min(settings.rollout_envs, (rollouts + threads - 1) / threads));
  XG_ASSIGN_OR_RETURN(const std::vector<std::vector<nn::Network*>> qs,
                      BatchQ(*job.weights, threads));
  std::vector<RestoredEpisode> extra;
  extra.reserve(threads * width);
  std::vector<RolloutWorker> workers(threads);
  workers[0].starts = {&*restored};
  for (size_t i = 1; i < threads * width; ++i) {
    if (rollout_envs_.size() < i) {
      XG_ASSIGN_OR_RETURN(std::unique_ptr<env::CarRacingEnv> created,
                          agent::CreateEnv(settings.state));
      rollout_envs_.push_back(std::move(created));
    }
    StatusOr<RestoredEpisode> again =
        RestoredEpisode::Restore(snapshot, limits, rollout_envs_[i - 1].get());
    if (!again.ok()) return again.status().WithContext("snapshot");
    extra.push_back(std::move(again).value());
    workers[i / width].starts.push_back(&extra.back());
  }
  for (size_t t = 0; t < threads; ++t) {
    workers[t].q = qs[t][0];
    workers[t].members.assign(qs[t].begin() + 1, qs[t].end());
  }
  XG_ASSIGN_OR_RETURN(GroundTruthResult result,
                      RunGroundTruthParallel(workers, options));
  proto::GroundTruthReply* gt = reply.mutable_ground_truth();
  gt->set_weights_version(policy_.version());
  gt->set_epsilon(options.epsilon);
  gt->set_seed(options.seed);
  gt->set_start_step(step);
  gt->set_agent_steps(result.agent_steps);
  gt->set_seconds(
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
          .count());
  for (const ActionOutcome& o : result.actions) {
    proto::ActionGroundTruth* a = gt->add_actions();
    a->set_action(o.action);
    a->set_rollouts(o.rollouts);
    a->set_lap_finished(o.lap_finished);
    a->set_p_monte_carlo(double(o.lap_finished) / o.rollouts);
    const WilsonInterval ci = Wilson(o.lap_finished, o.rollouts);
    a->set_wilson_low(ci.low);
    a->set_wilson_high(ci.high);
    a->set_mean_return(o.sum_return / o.rollouts);
    a->set_mean_steps(double(o.sum_steps) / o.rollouts);
    a->set_cut_by_horizon(o.cut_by_horizon);
    const proto::ActionExplanation& est = e.actions(o.action);
    a->set_p_learning(est.p_learning());
    a->set_p_introspection_rectified(est.p_introspection_rectified());
    a->set_p_introspection_normalized(est.p_introspection_normalized());
  }
  *gt->mutable_explanation() = std::move(e);
  gt->set_text(GroundTruthText(*gt, info.source()));
  return reply;
}

}  // namespace xgdrl::explainer
