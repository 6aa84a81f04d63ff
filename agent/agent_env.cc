#include "agent/agent_env.h"

#include <string>
#include <utility>

#include "common/check.h"

namespace xgdrl::agent {
namespace {

env::ProtocolOptions OptionsOf(const proto::EnvConfig& config) {
  env::ProtocolOptions o;
  o.repeat = static_cast<int>(config.frame_skip());
  o.max_env_frames = static_cast<int>(config.max_frames());
  if (config.protocol() == proto::EnvConfig::PAPER) {
    o.full_gas_bonus = config.gas_reward_scale();
    o.negative_grace_steps =
        static_cast<int>(config.negative_streak_after_steps());
    o.negative_patience = static_cast<int>(config.negative_streak_limit());
    o.end_on_negative_return = config.end_on_negative_return();
    o.skipped_tile_penalty = config.skipped_tile_penalty();
    o.skipped_tile_window = static_cast<int>(config.skipped_tile_window());
  } else {  // GYMNASIUM: the env's rewards and ends, and the time limit
    o.full_gas_bonus = 1.0;
    o.negative_patience = 0;
    o.end_on_negative_return = false;
  }
  return o;
}

}  // namespace

StatusOr<std::unique_ptr<env::CarRacingEnv>> CreateEnv(const StateSpec& spec,
                                                       bool render) {
  XG_RETURN_IF_ERROR(ValidateStateSpec(spec, "env."));
  if (spec.frame_size != env::kStateWidth) {
    return InvalidArgumentError(
        "env.frame_size must be " + std::to_string(env::kStateWidth) +
        " (the renderer's state size), got " + std::to_string(spec.frame_size));
  }
  if (spec.num_actions % 4 != 0 ||
      spec.num_actions > 4 * env::kMaxSteerLevels) {
    return InvalidArgumentError(
        "env.num_actions must be 4 x the steer values (12 for the paper's "
        "set, at most " +
        std::to_string(4 * env::kMaxSteerLevels) + "; env/action.h), got " +
        std::to_string(spec.num_actions));
  }
  env::EnvOptions options;
  options.render = render;
  options.frame_stack_depth = spec.frame_stack;
  options.render_options.state_backend = spec.state_backend;
  return env::CarRacingEnv::Create(options);
}

StatusOr<env::DiscreteActionSet> ActionSetOf(const proto::EnvConfig& config) {
  XG_ASSIGN_OR_RETURN(
      env::DiscreteActionSet set,
      env::DiscreteActionSet::Create(
          {config.steer().begin(), config.steer().end()},
          config.brake() > 0 ? config.brake() : env::kPaperBrake));
  if (config.num_actions() != 0 &&
      config.num_actions() != static_cast<uint32_t>(set.size())) {
    return InvalidArgumentError(
        "env.num_actions must be 4 x the steer values (" +
        std::to_string(set.size()) + " for " +
        std::to_string(set.steer().size()) + "), got " +
        std::to_string(config.num_actions()));
  }
  return set;
}

AgentEnv::AgentEnv(env::CarRacingEnv* env, const proto::EnvConfig& config)
    : env_(env), protocol_(env, OptionsOf(config)) {
  StatusOr<env::DiscreteActionSet> actions = ActionSetOf(config);
  XG_CHECK(actions.ok()) << actions.status();
  actions_ = *std::move(actions);
}

Status AgentEnv::Reset(uint64_t track_seed) {
  XG_RETURN_IF_ERROR(env_->Reset(track_seed));
  protocol_.BeginEpisode();
  ended_ = false;
  return Status::Ok();
}

StatusOr<AgentStep> AgentEnv::Step(const env::Action& action) {
  if (ended_) {
    return FailedPreconditionError("the episode ended; call Reset first");
  }
  XG_ASSIGN_OR_RETURN(env::ProtocolStepResult s, protocol_.Step(action));
  AgentStep out;
  out.raw_reward = s.raw_reward;
  out.reward = s.reward;
  out.env_frames = s.env_steps;
  out.lap_finished = s.lap_finished;
  out.terminal = s.terminated;
  out.truncated = s.truncated || s.early_stop;
  ended_ = out.done();
  return out;
}

StatusOr<AgentStep> AgentEnv::StepDiscrete(int action) {
  XG_ASSIGN_OR_RETURN(env::Action a, actions_.At(action));
  return Step(a);
}

}  // namespace xgdrl::agent
