#include "explainer/explainer_core.h"

#include <algorithm>
#include <thread>
#include <utility>

#include "agent/agent_env.h"
#include "common/least_recent.h"
#include "explainer/state_input.h"
#include "nn/net_config.h"
#include "transport/config_loader.h"

namespace xgdrl::explainer {

proto::StateInfo ActorStateInfo(const proto::ActorState& state) {
  proto::StateInfo info;
  info.set_source("actor " + std::to_string(state.actor_id()));
  info.set_actor_id(state.actor_id());
  info.set_episode(state.episode());
  info.set_step(state.step());
  info.set_epsilon(state.epsilon());
  info.set_actor_weights_version(state.weights_version());
  return info;
}

std::optional<uint32_t> OptionalAction(const proto::ExplainRequest& r) {
  if (!r.has_action()) return std::nullopt;
  return r.action();
}

StatusOr<ExplainerSettings> ResolveSettings(const proto::RunConfig& config) {
  const proto::ExplainerConfig& c = config.explainer();
  ExplainerSettings s;
  s.fixed_goal_reward = c.fixed_goal_reward();
  if (s.fixed_goal_reward < 0) {
    return InvalidArgumentError("explainer.fixed_goal_reward must be >= 0");
  }
  s.sigma = c.sigma();
  if (!(s.sigma >= 0 && s.sigma < 1)) {
    return InvalidArgumentError("explainer.sigma must be in [0, 1)");
  }
  if (c.normalization_window() > 0) {
    s.normalization_window = c.normalization_window();
  }
  if (c.max_rollouts_per_action() > 0) {
    s.max_rollouts_per_action = c.max_rollouts_per_action();
  }
  if (c.max_rollout_agent_steps() > 0) {
    s.max_rollout_agent_steps = c.max_rollout_agent_steps();
  }
  if (c.max_request_bytes() > 0) {
    if (c.max_request_bytes() > (64u << 20)) {
      return InvalidArgumentError("explainer.max_request_bytes above 64 MiB");
    }
    s.max_request_bytes = c.max_request_bytes();
  }
  s.max_actor_state_age_s = c.max_actor_state_age_s();
  XG_RETURN_IF_ERROR(transport::ValidateEnvConfig(config));
  s.state = transport::StateSpecOf(config);
  XG_ASSIGN_OR_RETURN(s.actions, agent::ActionSetOf(config.env()));
  s.frame_skip = config.env().frame_skip();
  s.max_frames = config.env().max_frames();
  s.track_dir = config.explainer().track_dir();
  if (c.ground_truth_threads() > 64) {
    return InvalidArgumentError("explainer.ground_truth_threads above 64");
  }
  s.ground_truth_threads =
      c.ground_truth_threads() > 0
          ? c.ground_truth_threads()
          : std::max(1u, std::thread::hardware_concurrency());
  return s;
}

void LiveActors::Put(proto::ActorState state, Clock::time_point received) {
  const uint32_t id = state.actor_id();
  if (actors_.size() >= kMaxLiveActors && actors_.count(id) == 0) {
    EraseLeastRecent(&actors_, [](const Entry& e) { return e.received; });
  }
  actors_[id] = Entry{std::move(state), received};
}

StatusOr<const LiveActors::Entry*> LiveActors::Find(uint32_t actor_id) const {
  auto it = actors_.find(actor_id);
  if (it == actors_.end()) {
    std::string known;
    for (const auto& [id, entry] : actors_) {
      known += (known.empty() ? "" : ", ") + std::to_string(id);
    }
    return NotFoundError("unknown actor " + std::to_string(actor_id) +
                         " (actors with a live state: " +
                         (known.empty() ? "none" : known) + ")");
  }
  if (max_age_s_ > 0) {
    const double age =
        std::chrono::duration<double>(Clock::now() - it->second.received)
            .count();
    if (age > max_age_s_) {
      return FailedPreconditionError(
          "actor " + std::to_string(actor_id) + "'s latest state is " +
          std::to_string(age) + " s old; is the actor still running?");
    }
  }
  return &it->second;
}

std::vector<uint32_t> LiveActors::ids() const {
  std::vector<uint32_t> out;
  for (const auto& [id, entry] : actors_) out.push_back(id);
  return out;
}

ExplainerCore::ExplainerCore(const ExplainerSettings& settings,
                             CalibrationSet calibration)
    : settings_(settings),
      calibration_(std::move(calibration)),
      window_(settings.normalization_window) {}

StatusOr<GoalReward> ExplainerCore::Goal(bool running_known,
                                         double running_return,
                                         const std::string& what) const {
  if (settings_.fixed_goal_reward > 0) {
    return GoalReward{settings_.fixed_goal_reward,
                      "success mode: the return of a finished lap "
                      "(explainer.fixed_goal_reward)"};
  }
  if (!running_known) {
    return InvalidArgumentError(
        "paper mode needs the episode's running return as R_T: send "
        "running_return with the frames (xgdrl-explain --running-return)");
  }
  return GoalReward{running_return,
                    "paper mode: the running return of " + what};
}

float ExplainerCore::TimeLeft(uint32_t agent_step,
                              const proto::EnvConfig* episode_env) const {
  uint32_t skip = settings_.frame_skip, frames = settings_.max_frames;
  if (episode_env != nullptr && episode_env->frame_skip() > 0 &&
      episode_env->max_frames() > 0) {
    skip = episode_env->frame_skip();
    frames = episode_env->max_frames();
  }
  return nn::TimeLeftFraction(agent_step, skip, frames);
}

StatusOr<proto::Explanation> ExplainerCore::ExplainState(
    agent::LocalPolicy* policy, const std::vector<uint8_t>& pixels,
    const StateFacts& facts, proto::Question question,
    std::optional<uint32_t> action, const GoalReward& goal) {
  if (!policy->has_q()) {
    return FailedPreconditionError(
        "no weights yet: the explainer has not received a WeightsUpdate");
  }
  const std::vector<float> input = ToNetworkInput(pixels);
  ExplainInputs inputs;
  inputs.question = question;
  if (action.has_value()) inputs.action = static_cast<int>(*action);
  inputs.q = policy->Q(input.data());
  if (policy->has_p()) inputs.p = policy->P(input.data());
  if (policy->has_s() &&
      (facts.agent_step.has_value() || !policy->s_time_aware()) &&
      (facts.lap_left.has_value() || !policy->s_lap_aware())) {
    inputs.s = policy->S(
        input.data(), TimeLeft(facts.agent_step.value_or(0), facts.episode_env),
        facts.lap_left.value_or(0.0f));
  }
  inputs.tiles_left_behind = facts.tiles_left_behind;
  inputs.lap_left = facts.lap_left;
  inputs.calibration = &calibration_;
  inputs.actions = &settings_.actions;
  inputs.goal = goal;
  inputs.sigma = settings_.sigma;
  inputs.weights_version = policy->version();
  MutexLock lock(&window_mutex_);
  return BuildExplanation(inputs, &window_);
}

StatusOr<EpisodeJob> ExplainerCore::GroundTruthJob(
    const proto::ExplainEnvelope& request, const LiveActors& actors) const {
  const proto::GroundTruthRequest& r = request.ground_truth_request();
  EpisodeJob job;
  job.request_id = request.request_id();
  job.request = request;
  if (r.state().source_case() == proto::StateSource::kActorId) {
    XG_ASSIGN_OR_RETURN(const LiveActors::Entry* live,
                        actors.Find(r.state().actor_id()));
    job.actor = live->state;
  } else if (r.state().source_case() != proto::StateSource::kSnapshot) {
    return InvalidArgumentError(
        "ground truth needs an actor or an episode snapshot (frames alone "
        "cannot be rolled out)");
  }
  if (r.rollouts_per_action() < 1 ||
      r.rollouts_per_action() > settings_.max_rollouts_per_action) {
    return OutOfRangeError("rollouts per action must be 1.." +
                           std::to_string(settings_.max_rollouts_per_action));
  }
  return job;
}

StatusOr<proto::Explanation> ExplainerCore::ExplainInline(
    const proto::ExplainRequest& r, const LiveActors& actors,
    agent::LocalPolicy* policy) {
  std::vector<uint8_t> pixels;
  GoalReward goal;
  StateFacts facts;
  proto::StateInfo info;
  const proto::ActorState* actor_state = nullptr;
  if (r.state().source_case() == proto::StateSource::kActorId) {
    XG_ASSIGN_OR_RETURN(const LiveActors::Entry* live,
                        actors.Find(r.state().actor_id()));
    actor_state = &live->state;
    XG_RETURN_IF_ERROR(DecodeFrames(actor_state->frames(),
                                    settings_.state.frame_stack,
                                    settings_.state.frame_size, &pixels));
    const std::string what = "actor " + std::to_string(r.state().actor_id()) +
                             "'s episode " +
                             std::to_string(actor_state->episode()) +
                             " at step " + std::to_string(actor_state->step());
    XG_ASSIGN_OR_RETURN(goal, Goal(true, actor_state->running_return(), what));
    info = ActorStateInfo(*actor_state);
    info.set_state_age_s(
        std::chrono::duration<double>(LiveActors::Clock::now() - live->received)
            .count());
    facts.agent_step = actor_state->step();
    if (actor_state->snapshot().has_env()) {
      facts.episode_env = &actor_state->snapshot().env();
    }
    if (actor_state->has_tiles_left_behind()) {
      facts.tiles_left_behind = static_cast<int>(
          std::min<uint32_t>(actor_state->tiles_left_behind(), 1u << 20));
    }
    if (actor_state->has_lap_left() && actor_state->lap_left() >= 0.0f &&
        actor_state->lap_left() <= 1.0f) {
      facts.lap_left = actor_state->lap_left();
    }
  } else {
    const proto::FrameSet& set = r.state().frames();
    XG_RETURN_IF_ERROR(DecodeFrames(set.frames(), settings_.state.frame_stack,
                                    settings_.state.frame_size, &pixels));
    XG_ASSIGN_OR_RETURN(goal,
                        Goal(set.has_running_return(), set.running_return(),
                             "the client's episode (sent with the frames)"));
    info.set_source("client frames");
  }
  XG_ASSIGN_OR_RETURN(proto::Explanation e,
                      ExplainState(policy, pixels, facts, r.question(),
                                   OptionalAction(r), goal));
  *e.mutable_state() = info;
  if (r.include_frames()) {
    if (actor_state != nullptr) {
      *e.mutable_frames() = actor_state->frames();
    } else {
      XG_RETURN_IF_ERROR(AppendPngFrames(pixels, settings_.state.frame_stack,
                                         settings_.state.frame_size,
                                         e.mutable_frames()));
    }
  }
  return e;
}

}  // namespace xgdrl::explainer
