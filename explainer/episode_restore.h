// Rebuilding an episode state from a proto::EpisodeSnapshot, exactly as the
// actor stepped it: the track (reset seed or JSON file), then every logged
// agent action through agent::AgentEnv (frame skip, PAPER or GYMNASIUM
// rules, env.max_frames), so the frame stack, the running return and the
// protocol's counters are the actor's.
//
// RestoredEpisode is the start point of Monte-Carlo rollouts: Rewind() puts
// the env and the protocol back to it bitwise (CarRacingEnv::Restore, no
// rendering) however far a rollout went.
//
// The env is borrowed (one per thread; it must render). Not thread-safe.
#ifndef XGDRL_EXPLAINER_EPISODE_RESTORE_H_
#define XGDRL_EXPLAINER_EPISODE_RESTORE_H_

#include <cstdint>
#include <string>
#include <vector>

#include "agent/agent_env.h"
#include "common/state_spec.h"
#include "common/status.h"
#include "env/car_racing_env.h"
#include "proto/explain.pb.h"

namespace xgdrl::explainer {

struct SnapshotLimits {
  StateSpec state;  // the explainer's: snapshots must match it
  // Where EpisodeSnapshot.track_file names may be read (explainer.track_dir);
  // empty: track_file is refused (PERMISSION_DENIED).
  std::string track_dir;
};

class RestoredEpisode {
 public:
  // Validates and replays `snapshot` on `env`. InvalidArgument for an
  // action index out of range, a frame_skip or frame stack the env cannot
  // honour, an action set (env.steer, env.brake) refused or not of the
  // explainer's size, a log that ends the episode before its last action, a
  // track_file name with a '/'; NotFound for a missing track file;
  // PermissionDenied for a track_file without limits.track_dir.
  static StatusOr<RestoredEpisode> Restore(
      const proto::EpisodeSnapshot& snapshot, const SnapshotLimits& limits,
      env::CarRacingEnv* env);

  // Puts env and protocol back to the restored state.
  Status Rewind();

  // The agent-env as restored (copy it to step a rollout; it points at the
  // borrowed env).
  const agent::AgentEnv& agent_env() const { return agent_env_; }
  env::CarRacingEnv* env() const { return env_; }
  // Agent steps replayed, the shaped return so far, the env frames left
  // before env.max_frames.
  int agent_steps() const { return agent_env_.agent_steps(); }
  double running_return() const { return agent_env_.episode_return(); }
  int remaining_agent_steps() const;
  const proto::EnvConfig& env_config() const { return env_config_; }
  // The state's frames (frame_stack x size x size gray bytes, oldest first).
  const std::vector<uint8_t>& pixels() const { return pixels_; }

 private:
  RestoredEpisode(env::CarRacingEnv* env, const proto::EnvConfig& config)
      : env_(env), env_config_(config), agent_env_(env, config) {}

  env::CarRacingEnv* env_;
  proto::EnvConfig env_config_;
  agent::AgentEnv agent_env_;
  env::EnvSnapshot start_;
  std::vector<uint8_t> pixels_;
};

}  // namespace xgdrl::explainer

#endif  // XGDRL_EXPLAINER_EPISODE_RESTORE_H_
