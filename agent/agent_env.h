// AgentEnv: the environment as the actor steps it, driven by EnvConfig
// (proto/config.proto): an env::PaperProtocol whose options come from the
// config. One agent step repeats the action env.frame_skip times
// (env::FrameSkipEnv, which renders only the last repeat), then:
//
//   PAPER      reward x gas_reward_scale when gas == 1 and brake == 0; the
//              episode is cut after negative_streak_limit consecutive
//              negative (unshaped) agent-step rewards once the agent step
//              count exceeds negative_streak_after_steps (limit 0: off), and
//              when end_on_negative_return and the shaped return drops
//              below 0; with skipped_tile_penalty, each tile left behind
//              unvisited costs that much (env::TileSkipCounter).
//   GYMNASIUM  the env's rewards and ends only (the same protocol with
//              every rule off).
//
// Both cut the episode once env.max_frames env frames were stepped. Cuts
// (time limit, early-end rules) are reported as truncated; leaving the
// playfield or finishing the lap as terminal.
//
// Holds a non-owning pointer to the env, which must outlive it. Not
// thread-safe.
#ifndef XGDRL_AGENT_AGENT_ENV_H_
#define XGDRL_AGENT_AGENT_ENV_H_

#include <cstdint>
#include <memory>

#include "common/state_spec.h"
#include "common/status.h"
#include "env/action.h"
#include "env/car_racing_env.h"
#include "env/env_wrappers.h"
#include "proto/config.pb.h"

namespace xgdrl::agent {

struct AgentStep {
  double reward = 0;       // shaped (what the replay stores)
  double raw_reward = 0;   // summed env reward
  bool terminal = false;   // a true end: off the playfield or lap finished
  bool truncated = false;  // cut by the time limit or an early-end rule
  bool lap_finished = false;
  int env_frames = 0;  // env steps executed, 1..frame_skip
  bool done() const { return terminal || truncated; }
};

// The env for agents of `spec`: frame_stack frames in its state stack,
// rendering unless render is false. InvalidArgument unless spec.frame_size
// is the renderer's (env::kStateWidth) and spec.num_actions a discrete set's
// (4 x 1..env::kMaxSteerLevels); renderer errors pass through.
StatusOr<std::unique_ptr<env::CarRacingEnv>> CreateEnv(const StateSpec& spec,
                                                       bool render = true);

// The discrete set of `config` (env.steer, env.brake; brake 0 is the
// paper's 0.2). InvalidArgument for a set env::DiscreteActionSet refuses,
// or when env.num_actions is set (non-zero) and not the set's size. Every
// role that steps an env calls it before it does.
StatusOr<env::DiscreteActionSet> ActionSetOf(const proto::EnvConfig& config);

class AgentEnv {
 public:
  // REQUIRES: env != nullptr; config accepted by ValidateEnvConfig (or at
  // least its ActionSetOf ok: a refused set is a checked failure).
  AgentEnv(env::CarRacingEnv* env, const proto::EnvConfig& config);

  // Starts an episode on the track of `track_seed`.
  Status Reset(uint64_t track_seed);
  // FailedPrecondition after the episode ended (Reset first).
  StatusOr<AgentStep> Step(const env::Action& action);
  // Step(the config's discrete set's action `action`); OutOfRange for an
  // index outside the set.
  StatusOr<AgentStep> StepDiscrete(int action);
  const env::DiscreteActionSet& actions() const { return actions_; }

  env::CarRacingEnv* env() { return env_; }
  int agent_steps() const { return protocol_.agent_steps(); }
  int env_frames() const { return protocol_.env_frames(); }
  double episode_return() const { return protocol_.shaped_total(); }

 private:
  env::CarRacingEnv* env_;
  env::PaperProtocol protocol_;
  env::DiscreteActionSet actions_;  // the config's (env.steer, env.brake)
  bool ended_ = true;               // until the first Reset
};

}  // namespace xgdrl::agent

#endif  // XGDRL_AGENT_AGENT_ENV_H_
