// The training step: loss gradient + Adam update on an online network.
//
// Step(batch) splits the batch into minibatches of minibatch_size (0 = the
// whole batch) and for each one computes the gradient and applies one Adam
// update, in order. minibatch_size = 32 on a batch of 64 reproduces the
// paper's Keras model.fit(batch of 64) with the default batch_size 32, which
// made two gradient steps per call. TD errors are those of each sample's own
// minibatch, measured before that minibatch's update.
//
// Target networks are separate Network objects refreshed with
// Network::CopyParamsFrom; the caller computes the targets with them.
//
// Not thread-safe. The network is borrowed and must outlive the trainer.
#ifndef XGDRL_NN_TRAINER_H_
#define XGDRL_NN_TRAINER_H_

#include "common/status.h"
#include "nn/adam.h"
#include "nn/loss.h"
#include "nn/network.h"

namespace xgdrl::nn {

struct TrainerConfig {
  LossConfig loss;
  AdamConfig adam;
  int minibatch_size = 0;  // 0 or >= batch size: one gradient step per Step
};

class Trainer {
 public:
  Trainer(Network* net, const TrainerConfig& config)
      : net_(net), config_(config), adam_(config.adam) {}

  // Returns the loss averaged over the batch (each minibatch's loss weighted
  // by its size, as Keras reports it). Writes td_errors[i] = target_i -
  // prediction_i (n values) if not null; the replay uses |td| as priority.
  // InvalidArgument on a bad batch (see Network::ComputeGradients) or a
  // non-finite loss or gradient (that minibatch's update is skipped, so
  // non-finite values never reach the weights); the network is unchanged if
  // the first minibatch is rejected.
  StatusOr<float> Step(const TrainBatch& batch, float* td_errors);

  Network* network() { return net_; }
  const TrainerConfig& config() const { return config_; }
  Adam& adam() { return adam_; }
  const Adam& adam() const { return adam_; }

 private:
  Network* net_;
  TrainerConfig config_;
  Adam adam_;
};

}  // namespace xgdrl::nn

#endif  // XGDRL_NN_TRAINER_H_
