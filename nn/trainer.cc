#include "nn/trainer.h"

#include <algorithm>
#include <cmath>

namespace xgdrl::nn {

StatusOr<float> Trainer::Step(const TrainBatch& batch, float* td_errors) {
  if (batch.n < 1) return InvalidArgumentError("empty training batch");
  const int mb = config_.minibatch_size > 0
                     ? std::min(config_.minibatch_size, batch.n)
                     : batch.n;
  const int64_t in = net_->input_size();
  double total = 0.0;
  for (int begin = 0; begin < batch.n; begin += mb) {
    const int count = std::min(mb, batch.n - begin);
    TrainBatch part;
    part.states = batch.states != nullptr ? batch.states + begin * in : nullptr;
    part.state_bytes =
        batch.state_bytes != nullptr ? batch.state_bytes + begin * in : nullptr;
    part.actions = batch.actions + begin;
    part.targets = batch.targets + begin;
    part.weights = batch.weights != nullptr ? batch.weights + begin : nullptr;
    const int64_t e = net_->config().extra_inputs;
    part.extras = batch.extras != nullptr ? batch.extras + begin * e : nullptr;
    part.n = count;
    XG_ASSIGN_OR_RETURN(
        float loss, net_->ComputeGradients(
                        part, config_.loss,
                        td_errors != nullptr ? td_errors + begin : nullptr));
    // A non-finite loss or gradient never reaches the weights.
    if (!std::isfinite(loss) || !net_->flat_grads().allFinite()) {
      return InvalidArgumentError(
          "non-finite loss or gradient: the update is skipped");
    }
    adam_.Step(net_->params());
    total += static_cast<double>(loss) * count;
  }
  return static_cast<float>(total / batch.n);
}

}  // namespace xgdrl::nn
