#include "learner/checkpoint.h"

#include "nn/io/learner_checkpoint_file.h"
#include "nn/io/proto_convert.h"
#include "transport/wire_limits.h"

namespace xgdrl::learner {
namespace {

nn::CheckpointedNetwork Checkpointed(const nn::Network& online,
                                     const nn::Adam& adam,
                                     const nn::Network& target) {
  return {nn::CheckpointToProto(online, adam),
          nn::WeightsToProto(target, nn::TensorEncoding::kRawBytes)};
}

Status Restore(const nn::CheckpointedNetwork& n, nn::Network* online,
               nn::Adam* adam, nn::Network* target) {
  XG_RETURN_IF_ERROR(nn::CheckpointFromProto(n.online, online, adam));
  return nn::WeightsFromProto(n.target, target);
}

}  // namespace

Status SaveLearnerCheckpoint(const std::string& path,
                             proto::LearnerCheckpointHeader header,
                             UpdateCore* core,
                             std::vector<proto::NnWeights> q_ensemble) {
  nn::LearnerCheckpointFile file;
  file.header = std::move(header);
  file.q_ensemble = std::move(q_ensemble);
  file.q = Checkpointed(core->q(), core->q_trainer().adam(), core->q_target());
  if (core->has_p()) {
    file.p =
        Checkpointed(core->p(), core->p_trainer().adam(), core->p_target());
  }
  if (core->has_s()) {
    file.success =
        Checkpointed(core->s(), core->s_trainer().adam(), core->s_target());
  }
  return nn::WriteLearnerCheckpointFile(path, std::move(file));
}

StatusOr<proto::LearnerCheckpointHeader> LoadLearnerCheckpoint(
    const std::string& path, UpdateCore* core,
    std::vector<proto::NnWeights>* q_ensemble) {
  XG_ASSIGN_OR_RETURN(nn::LearnerCheckpointFile file,
                      nn::ReadLearnerCheckpointFile(path));
  if (q_ensemble != nullptr) {
    const std::string architecture =
        file.q.online.weights().architecture().SerializeAsString();
    for (const proto::NnWeights& member : file.q_ensemble) {
      if (member.architecture().SerializeAsString() != architecture) {
        return InvalidArgumentError(
            path +
            ": a member of its Q ensemble has another architecture "
            "than its Q-network");
      }
      // Broadcast as they are: a member actors would refuse is refused here.
      XG_RETURN_IF_ERROR(nn::NetworkFromProto(member).status().WithContext(
          path + ": a member of its Q ensemble"));
    }
    int64_t bytes = file.q.online.weights().ByteSizeLong();
    if (file.p) bytes += file.p->online.weights().ByteSizeLong();
    if (file.success) bytes += file.success->online.weights().ByteSizeLong();
    for (const proto::NnWeights& member : file.q_ensemble) {
      bytes += member.ByteSizeLong();
    }
    if (!file.q_ensemble.empty() &&
        bytes > transport::kMaxWeightsMessageBytes) {
      return InvalidArgumentError(
          path + ": its networks with the Q ensemble take " +
          std::to_string(bytes) +
          " bytes, more than a WeightsUpdate may carry");
    }
    *q_ensemble = std::move(file.q_ensemble);
  }
  if (file.p.has_value() != core->has_p()) {
    return FailedPreconditionError(
        path + (file.p.has_value()
                    ? " has a P-network but learner.train_p is off"
                    : " has no P-network but learner.train_p is on"));
  }
  if (file.success.has_value() != core->has_s()) {
    return FailedPreconditionError(
        path + (file.success.has_value()
                    ? " has a success network but learner.success_p.train "
                      "is off"
                    : " has no success network but learner.success_p.train "
                      "is on"));
  }
  XG_RETURN_IF_ERROR(Restore(file.q, &core->q(), &core->q_trainer().adam(),
                             &core->q_target()));
  if (file.p.has_value()) {
    XG_RETURN_IF_ERROR(Restore(*file.p, &core->p(), &core->p_trainer().adam(),
                               &core->p_target()));
  }
  if (file.success.has_value()) {
    XG_RETURN_IF_ERROR(Restore(*file.success, &core->s(),
                               &core->s_trainer().adam(), &core->s_target()));
  }
  return file.header;
}

}  // namespace xgdrl::learner
