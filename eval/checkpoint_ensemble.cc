#include "eval/checkpoint_ensemble.h"

#include <utility>

#include "nn/io/proto_convert.h"
#include "transport/wire_limits.h"

namespace xgdrl::eval {

StatusOr<nn::LearnerCheckpointFile> EnsembleCheckpoints(
    const std::vector<std::string>& paths) {
  if (paths.empty()) {
    return InvalidArgumentError("no checkpoint for the ensemble");
  }
  XG_ASSIGN_OR_RETURN(nn::LearnerCheckpointFile first,
                      nn::ReadLearnerCheckpointFile(paths[0]));
  first.q_ensemble.clear();
  const std::string architecture =
      first.q.online.weights().architecture().SerializeAsString();
  for (size_t i = 1; i < paths.size(); ++i) {
    XG_ASSIGN_OR_RETURN(nn::LearnerCheckpointFile member,
                        nn::ReadLearnerCheckpointFile(paths[i]));
    proto::NnWeights* q = member.q.online.mutable_weights();
    if (q->architecture().SerializeAsString() != architecture) {
      return InvalidArgumentError(paths[i] +
                                  ": its Q-network architecture differs from " +
                                  paths[0] + "'s");
    }
    XG_RETURN_IF_ERROR(nn::NetworkFromProto(*q).status().WithContext(
        paths[i] + ": its Q-network"));
    first.q_ensemble.push_back(std::move(*q));
  }
  if (first.q_ensemble.size() > nn::kMaxQEnsembleMembers) {
    return InvalidArgumentError("at most " +
                                std::to_string(nn::kMaxQEnsembleMembers + 1) +
                                " checkpoints in a Q ensemble");
  }
  // A cluster resumed from the file broadcasts every network in one
  // WeightsUpdate.
  int64_t bytes = first.q.online.weights().ByteSizeLong();
  if (first.p) bytes += first.p->online.weights().ByteSizeLong();
  if (first.success) bytes += first.success->online.weights().ByteSizeLong();
  for (const proto::NnWeights& member : first.q_ensemble) {
    bytes += member.ByteSizeLong();
  }
  if (bytes > transport::kMaxWeightsMessageBytes) {
    return InvalidArgumentError(
        "the ensemble's networks take " + std::to_string(bytes) +
        " bytes, more than a WeightsUpdate may carry (" +
        std::to_string(transport::kMaxWeightsMessageBytes) + ")");
  }
  return first;
}

Status WriteEnsembleCheckpoint(const std::vector<std::string>& paths,
                               const std::string& out) {
  XG_ASSIGN_OR_RETURN(nn::LearnerCheckpointFile file,
                      EnsembleCheckpoints(paths));
  return nn::WriteLearnerCheckpointFile(out, std::move(file));
}

}  // namespace xgdrl::eval
