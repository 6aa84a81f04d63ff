#include "eval/checkpoint_weights.h"

#include <algorithm>

#include "nn/io/learner_checkpoint_file.h"
#include "nn/io/proto_convert.h"
#include "nn/net_config.h"
#include "transport/config_loader.h"

namespace xgdrl::eval {
namespace {

// The online network's weights as a WeightsUpdate carries them.
std::string OnlineWeights(const nn::CheckpointedNetwork& n, uint64_t version) {
  proto::NnWeights weights = n.online.weights();
  weights.set_version(version);
  return weights.SerializeAsString();
}

// The checkpoint's Q must take the config's state and act in its action set.
Status CheckStateAndActions(const proto::RunConfig& config,
                            const nn::LearnerCheckpointFile& file,
                            const std::string& path) {
  XG_ASSIGN_OR_RETURN(
      const nn::NetConfig q,
      nn::ArchitectureFromProto(file.q.online.weights().architecture()));
  XG_RETURN_IF_ERROR(transport::ValidateEnvConfig(config));
  const StateSpec spec = transport::StateSpecOf(config);
  if (q.in_channels != spec.frame_stack || q.in_size != spec.frame_size ||
      q.num_actions != spec.num_actions) {
    StateSpec of_q;
    of_q.frame_stack = q.in_channels;
    of_q.frame_size = q.in_size;
    of_q.num_actions = q.num_actions;
    return FailedPreconditionError(
        "checkpoint " + path + " has a Q-network for states of " +
        of_q.ToString() + "; the config says " + spec.ToString());
  }
  return Status::Ok();
}

}  // namespace

StatusOr<proto::RunConfig> CheckpointRunConfig(const std::string& path) {
  StatusOr<proto::LearnerCheckpointHeader> header =
      nn::ReadLearnerCheckpointHeader(path);
  if (!header.ok()) return header.status();  // its message names the path
  if (!header->has_run_config()) {
    return FailedPreconditionError(
        "checkpoint " + path +
        " records no run configuration (written by an older learner); "
        "pass the run's --config FILE and --set overrides");
  }
  return header->run_config();
}

StatusOr<proto::RunConfig> ToolRunConfig(
    const transport::ConfigFlags& config_flags, const std::string& checkpoint) {
  StatusOr<proto::RunConfig> config = InvalidArgumentError("no configuration");
  if (config_flags.path.empty()) {
    config = CheckpointRunConfig(checkpoint);
    if (!config.ok() &&
        config.status().code() != StatusCode::kFailedPrecondition) {
      return config.status();  // unreadable or corrupt: not a usage error
    }
    if (config.ok()) {
      Status o = transport::ApplyConfigOverrides(config_flags.sets, &*config);
      if (!o.ok()) config = o;
    }
  } else {
    config = transport::LoadConfig(config_flags);
  }
  if (config.ok()) {
    Status v = transport::ValidateEnvConfig(*config);
    if (!v.ok()) config = v;
  }
  if (!config.ok()) {
    return InvalidArgumentError(std::string(config.status().message()));
  }
  return config;
}

StatusOr<CheckpointWeights> LoadCheckpointWeights(
    const proto::RunConfig& config, const std::string& path) {
  StatusOr<nn::LearnerCheckpointFile> file =
      nn::ReadLearnerCheckpointFile(path);
  if (!file.ok()) return file.status().WithContext("checkpoint " + path);
  const bool want_p = config.learner().train_p();
  if (file->p.has_value() != want_p) {
    return FailedPreconditionError(
        "checkpoint " + path +
        (file->p.has_value() ? " has a P-network but learner.train_p is off"
                             : " has no P-network but learner.train_p is on") +
        " (try --set learner.train_p=" + (want_p ? "false" : "true") + ")");
  }
  XG_RETURN_IF_ERROR(CheckStateAndActions(config, *file, path));
  CheckpointWeights out;
  out.header = file->header;
  const uint64_t version =
      std::max<uint64_t>(1, file->header.weights_version());
  out.weights.set_version(version);
  out.weights.set_learner_step(file->header.learner_step());
  out.weights.set_network(OnlineWeights(file->q, version));
  if (file->p.has_value()) {
    out.weights.set_p_network(OnlineWeights(*file->p, version));
  }
  if (file->success.has_value()) {
    out.weights.set_p_success_network(OnlineWeights(*file->success, version));
  }
  for (proto::NnWeights member : file->q_ensemble) {
    member.set_version(version);
    out.weights.add_q_ensemble(member.SerializeAsString());
  }
  return out;
}

}  // namespace xgdrl::eval
