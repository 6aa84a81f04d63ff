#include "eval/checkpoint_weights.h"

#include <algorithm>
#include <memory>

#include "learner/checkpoint.h"
#include "learner/update_core.h"
#include "nn/io/proto_convert.h"

namespace xgdrl::eval {

StatusOr<proto::RunConfig> CheckpointRunConfig(const std::string& path) {
  StatusOr<proto::LearnerCheckpointHeader> header =
      learner::ReadLearnerCheckpointHeader(path);
  if (!header.ok()) return header.status();  // its message names the path
  if (!header->has_run_config()) {
    return FailedPreconditionError(
        "checkpoint " + path +
        " records no run configuration (written by an older learner); "
        "pass the run's --config FILE and --set overrides");
  }
  return header->run_config();
}

StatusOr<CheckpointWeights> LoadCheckpointWeights(
    const proto::RunConfig& config, const std::string& path) {
  XG_ASSIGN_OR_RETURN(learner::CoreConfig core_config,
                      learner::CoreConfigFromRunConfig(config));
  XG_ASSIGN_OR_RETURN(std::unique_ptr<learner::UpdateCore> core,
                      learner::UpdateCore::Create(core_config, nullptr));
  StatusOr<proto::LearnerCheckpointHeader> header =
      learner::LoadLearnerCheckpoint(path, core.get());
  if (!header.ok()) {
    Status s = header.status().WithContext("checkpoint " + path);
    if (s.code() == StatusCode::kFailedPrecondition) {
      s = FailedPreconditionError(s.message() + " (try --set learner.train_p=" +
                                  (core->has_p() ? "false" : "true") + ")");
    }
    return s;
  }
  CheckpointWeights out;
  out.header = *header;
  const uint64_t version = std::max<uint64_t>(1, header->weights_version());
  out.weights.set_version(version);
  out.weights.set_learner_step(header->learner_step());
  out.weights.set_network(
      nn::WeightsToProto(core->q(), nn::TensorEncoding::kRawBytes, version)
          .SerializeAsString());
  if (core->has_p()) {
    out.weights.set_p_network(
        nn::WeightsToProto(core->p(), nn::TensorEncoding::kRawBytes, version)
            .SerializeAsString());
  }
  if (core->has_s()) {
    out.weights.set_p_success_network(
        nn::WeightsToProto(core->s(), nn::TensorEncoding::kRawBytes, version)
            .SerializeAsString());
  }
  return out;
}

}  // namespace xgdrl::eval
