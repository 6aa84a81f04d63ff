#include "eval/checkpoint_average.h"

#include <memory>
#include <optional>
#include <utility>

#include "nn/io/proto_convert.h"
#include "nn/network.h"

namespace xgdrl::eval {
namespace {

// The running mean of one online network over the files read so far.
class MeanNetwork {
 public:
  // Adds one file's network; `path` names it in errors.
  Status Add(const proto::NnWeights& weights, const std::string& path) {
    XG_ASSIGN_OR_RETURN(std::unique_ptr<nn::Network> net,
                        nn::NetworkFromProto(weights));
    if (mean_ == nullptr) {
      mean_ = std::move(net);
      architecture_ = weights.architecture().SerializeAsString();
    } else {
      if (weights.architecture().SerializeAsString() != architecture_) {
        return InvalidArgumentError(
            path + ": its network architecture differs from the first file's");
      }
      // mean_k = mean_{k-1} + (x_k - mean_{k-1}) / k.
      mean_->SoftUpdateFrom(*net, 1.0f / static_cast<float>(count_ + 1));
    }
    ++count_;
    return Status::Ok();
  }
  // Writes the mean into `online` (raw float bytes, as the learner saves).
  void Store(proto::NnCheckpoint* online) const {
    const uint64_t version = online->weights().version();
    *online->mutable_weights() =
        nn::WeightsToProto(*mean_, nn::TensorEncoding::kRawBytes, version);
  }

 private:
  std::unique_ptr<nn::Network> mean_;
  std::string architecture_;
  int count_ = 0;
};

}  // namespace

StatusOr<nn::LearnerCheckpointFile> AverageCheckpoints(
    const std::vector<std::string>& paths) {
  if (paths.empty()) {
    return InvalidArgumentError("no checkpoint to average");
  }
  MeanNetwork q;
  std::optional<MeanNetwork> p, success;
  nn::LearnerCheckpointFile last;
  for (size_t i = 0; i < paths.size(); ++i) {
    XG_ASSIGN_OR_RETURN(nn::LearnerCheckpointFile file,
                        nn::ReadLearnerCheckpointFile(paths[i]));
    if (i == 0) {
      if (file.p) p.emplace();
      if (file.success) success.emplace();
    } else if (file.p.has_value() != p.has_value() ||
               file.success.has_value() != success.has_value()) {
      return InvalidArgumentError(
          paths[i] +
          ": it holds other networks (P, success) than the first file");
    }
    XG_RETURN_IF_ERROR(q.Add(file.q.online.weights(), paths[i]));
    if (p) XG_RETURN_IF_ERROR(p->Add(file.p->online.weights(), paths[i]));
    if (success) {
      XG_RETURN_IF_ERROR(
          success->Add(file.success->online.weights(), paths[i]));
    }
    last = std::move(file);
  }
  last.q_ensemble.clear();  // members of the last file only: not the mean's
  q.Store(&last.q.online);
  if (p) p->Store(&last.p->online);
  if (success) success->Store(&last.success->online);
  return last;
}

Status WriteAveragedCheckpoint(const std::vector<std::string>& paths,
                               const std::string& out) {
  XG_ASSIGN_OR_RETURN(nn::LearnerCheckpointFile file,
                      AverageCheckpoints(paths));
  return nn::WriteLearnerCheckpointFile(out, std::move(file));
}

}  // namespace xgdrl::eval
