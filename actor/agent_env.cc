#include "actor/agent_env.h"

namespace xgdrl::actor {

AgentEnv::AgentEnv(env::CarRacingEnv* env, const proto::EnvConfig& config)
    : env_(env),
      config_(config),
      skip_(env, static_cast<int>(config.frame_skip())) {}

Status AgentEnv::Reset(uint64_t track_seed) {
  XG_RETURN_IF_ERROR(env_->Reset(track_seed));
  agent_steps_ = 0;
  env_frames_ = 0;
  negative_run_ = 0;
  return_ = 0;
  ended_ = false;
  return Status::Ok();
}

StatusOr<AgentStep> AgentEnv::Step(const env::Action& action) {
  if (ended_) {
    return FailedPreconditionError("the episode ended; call Reset first");
  }
  XG_ASSIGN_OR_RETURN(env::SkipStepResult s, skip_.Step(action));
  ++agent_steps_;
  env_frames_ += s.env_steps;
  AgentStep out;
  out.raw_reward = s.reward;
  out.reward = s.reward;
  out.env_frames = s.env_steps;
  out.lap_finished = s.lap_finished;
  out.terminal = s.terminated;
  out.truncated = s.truncated;
  bool cut = env_frames_ >= static_cast<int>(config_.max_frames());
  if (config_.protocol() == proto::EnvConfig::PAPER) {
    if (action.gas == 1.0f && action.brake == 0.0f) {
      out.reward *= config_.gas_reward_scale();
    }
    // The streak counts unshaped rewards, as env::PaperProtocol does.
    negative_run_ =
        (agent_steps_ >
             static_cast<int>(config_.negative_streak_after_steps()) &&
         s.reward < 0)
            ? negative_run_ + 1
            : 0;
    const uint32_t limit = config_.negative_streak_limit();
    if (limit > 0 && negative_run_ >= static_cast<int>(limit)) cut = true;
  }
  return_ += out.reward;
  if (config_.protocol() == proto::EnvConfig::PAPER &&
      config_.end_on_negative_return() && return_ < 0) {
    cut = true;
  }
  if (!out.terminal && cut) out.truncated = true;
  ended_ = out.done();
  return out;
}

}  // namespace xgdrl::actor
