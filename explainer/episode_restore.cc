#include "explainer/episode_restore.h"

#include <memory>
#include <utility>

#include "env/action.h"
#include "env/track_io.h"

namespace xgdrl::explainer {
namespace {

// A peer names the track: read it only by plain name from the configured
// directory (never a path of the peer's choosing), or parse the bytes sent.
StatusOr<env::Track> SnapshotTrack(const proto::EpisodeSnapshot& snapshot,
                                   const SnapshotLimits& limits) {
  if (snapshot.track_case() == proto::EpisodeSnapshot::kTrackJson) {
    return env::ParseTrackJson(snapshot.track_json(), "snapshot track_json");
  }
  const std::string& name = snapshot.track_file();
  if (limits.track_dir.empty()) {
    return PermissionDeniedError(
        "snapshot track_file is refused: this explainer has no "
        "explainer.track_dir (send the file's contents as track_json)");
  }
  if (name.empty() || name == "." || name == ".." ||
      name.find('/') != std::string::npos ||
      name.find('\0') != std::string::npos) {
    return InvalidArgumentError(
        "snapshot track_file must be a plain file name in explainer.track_dir");
  }
  return env::ReadTrackJson(limits.track_dir + "/" + name);
}

}  // namespace

StatusOr<RestoredEpisode> RestoredEpisode::Restore(
    const proto::EpisodeSnapshot& snapshot, const SnapshotLimits& limits,
    env::CarRacingEnv* env) {
  proto::EnvConfig config = snapshot.env();
  if (config.frame_skip() < 1 || config.frame_skip() > 16) {
    return InvalidArgumentError("snapshot env.frame_skip must be 1..16, got " +
                                std::to_string(config.frame_skip()));
  }
  if (config.protocol() != proto::EnvConfig::PAPER &&
      config.protocol() != proto::EnvConfig::GYMNASIUM) {
    return InvalidArgumentError(
        "snapshot env.protocol must be PAPER or "
        "GYMNASIUM");
  }
  if (config.frame_stack() != 0 &&
      config.frame_stack() != static_cast<uint32_t>(limits.state.frame_stack)) {
    return InvalidArgumentError("snapshot frame_stack " +
                                std::to_string(config.frame_stack()) +
                                " differs from the explainer's " +
                                std::to_string(limits.state.frame_stack));
  }
  // The set's actions are the indices the snapshot replays and the outputs
  // of the explainer's networks: it must be a valid set of their size.
  StatusOr<env::DiscreteActionSet> actions = agent::ActionSetOf(config);
  if (!actions.ok()) {
    return InvalidArgumentError("snapshot env: " + actions.status().message());
  }
  if (actions->size() != limits.state.num_actions) {
    return InvalidArgumentError("snapshot action set has " +
                                std::to_string(actions->size()) +
                                " actions (env.steer), the explainer's " +
                                std::to_string(limits.state.num_actions));
  }
  if (config.max_frames() == 0 ||
      config.max_frames() > static_cast<uint32_t>(env::kMaxEpisodeSteps)) {
    config.set_max_frames(env::kMaxEpisodeSteps);
  }
  const size_t max_actions =
      (config.max_frames() + config.frame_skip() - 1) / config.frame_skip();
  if (static_cast<size_t>(snapshot.actions_size()) >= max_actions) {
    return InvalidArgumentError(
        "snapshot has " + std::to_string(snapshot.actions_size()) +
        " actions; the episode ends after " + std::to_string(max_actions));
  }
  RestoredEpisode episode(env, config);
  switch (snapshot.track_case()) {
    case proto::EpisodeSnapshot::kTrackSeed:
      XG_RETURN_IF_ERROR(episode.agent_env_.Reset(snapshot.track_seed()));
      break;
    case proto::EpisodeSnapshot::kTrackFile:
    case proto::EpisodeSnapshot::kTrackJson: {
      XG_ASSIGN_OR_RETURN(env::Track track, SnapshotTrack(snapshot, limits));
      // AgentEnv starts episodes from seeds only: reset its counters, then
      // swap the track (a fresh reset of the env on the file's track).
      XG_RETURN_IF_ERROR(episode.agent_env_.Reset(0));
      env->Reset(std::make_shared<const env::Track>(std::move(track)));
      break;
    }
    default:
      return InvalidArgumentError("snapshot without a track seed or file");
  }
  for (int i = 0; i < snapshot.actions_size(); ++i) {
    const uint32_t a = snapshot.actions(i);
    if (a >= static_cast<uint32_t>(limits.state.num_actions)) {
      return InvalidArgumentError("snapshot action " + std::to_string(i) +
                                  " is " + std::to_string(a) + ", not < " +
                                  std::to_string(limits.state.num_actions));
    }
    XG_ASSIGN_OR_RETURN(agent::AgentStep step,
                        episode.agent_env_.StepDiscrete(static_cast<int>(a)));
    if (step.done()) {
      return InvalidArgumentError(
          "the episode of the snapshot ends at agent "
          "step " +
          std::to_string(i) + " of " + std::to_string(snapshot.actions_size()));
    }
  }
  if (!env->frames_valid() ||
      env->frames().size() != limits.state.input_size()) {
    return InvalidArgumentError(
        "the env's frame stack does not match the "
        "explainer's state shape");
  }
  episode.pixels_.resize(env->frames().size());
  env->frames().WriteUint8(episode.pixels_.data());
  episode.start_ = env->Snapshot();
  return episode;
}

Status RestoredEpisode::Rewind() {
  XG_RETURN_IF_ERROR(env_->Restore(start_));
  return Status::Ok();
}

int RestoredEpisode::remaining_agent_steps() const {
  const int skip = static_cast<int>(env_config_.frame_skip());
  const int left =
      static_cast<int>(env_config_.max_frames()) - agent_env_.env_frames();
  return left <= 0 ? 0 : (left + skip - 1) / skip;
}

}  // namespace xgdrl::explainer
