#include "eval/checkpoint_ensemble.h"

#include <utility>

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
    first.q_ensemble.push_back(std::move(*q));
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
