// Refits a checkpoint's success network to the outcomes of the policy it
// explains (issue "Calibrated success probability").
//
// The learner trains the success network by bootstrapping on training
// episodes: epsilon-greedy at the actors' exploration, with the training
// protocol's shaping and early-end rules, over some 250 agent steps at
// gamma 1. The truth it is scored against is the explained policy's own
// episodes under Gymnasium's rules. This module closes that gap by Monte
// Carlo: it plays `episodes` episodes of the explained policy (epsilon-greedy
// on the checkpoint's Q, xgdrl-eval's episodes: seeds seed_base + i,
// unshaped, max_frames frames), records every `stride`-th state with the
// action taken and its side inputs (time left, lap left), labels each with
// whether its episode finished the lap, and trains the network on those
// labels (BCE on the taken action, Adam, minibatches in a seeded shuffle).
// A single episode's outcome is an unbiased sample of P(lap | s, a) under
// the policy, so no bootstrapping is involved.
//
// The last holdout_fraction of the episodes (whole episodes, so correlated
// states do not straddle the split; at least one when the fraction is > 0)
// are held out; after each epoch the
// held-out BCE is measured, and the network of the best epoch is kept
// (epoch 0: the checkpoint's own network, kept when no epoch beats it).
//
// Use seeds apart from the calibration and test seeds (the default,
// 3000000, is apart from validation's 2000000 and the evaluation's
// 1000000). Everything depends only on the inputs and the seeds, not on the
// worker count. Blocking; not thread-safe (it starts its own workers).
#ifndef XGDRL_EVAL_SUCCESS_FIT_H_
#define XGDRL_EVAL_SUCCESS_FIT_H_

#include <cstdint>
#include <string>
#include <vector>

#include "common/status.h"
#include "nn/network.h"
#include "proto/config.pb.h"
#include "proto/wire.pb.h"

namespace xgdrl::eval {

struct SuccessFitOptions {
  // Episodes.
  int episodes = 600;
  uint64_t seed_base = 3000000;
  double policy_epsilon = 0.02;  // the explained policy (the actors' final)
  int workers = 1;
  uint32_t max_frames = 1000;
  int stride = 5;  // a state every `stride` agent steps, from step 0
  // Training.
  int epochs = 10;
  int minibatch = 64;
  double learning_rate = 5e-4;
  double holdout_fraction = 0.15;  // of the episodes, the last ones
  uint64_t seed = 1;               // the shuffle
};

// The recorded states, one row per example, in (episode, step) order.
struct SuccessExamples {
  int state_size = 0;    // bytes of one stacked state (depth x size x size)
  int extra_inputs = 0;  // side values per example: 1 time left, 2 + lap left
  std::vector<uint8_t> pixels;  // size() x state_size
  std::vector<float> extras;    // size() x extra_inputs
  std::vector<int32_t> actions;
  std::vector<float> labels;  // 1 if the example's episode finished the lap
  std::vector<int32_t> episodes;
  int laps = 0;  // episodes that finished the lap
  int size() const { return static_cast<int>(actions.size()); }
};

struct EpochScore {
  int epoch = 0;           // 0: before training
  double train_loss = 0;   // mean minibatch loss of the epoch (0 for epoch 0)
  double holdout_bce = 0;  // on the taken actions of the held-out examples
  double holdout_brier = 0;
};

struct SuccessFitReport {
  int episodes = 0;
  int laps = 0;  // episodes that finished the lap
  int train_examples = 0;
  int holdout_examples = 0;
  double train_label_mean = 0;
  double holdout_label_mean = 0;
  std::vector<EpochScore> epochs;  // epoch 0 first
  int epoch_kept = 0;
  double collect_wall_s = 0;
  double train_wall_s = 0;
};

// Plays the episodes and records the examples (labels from the episodes'
// outcomes). extra_inputs is the success network's (0, 1 or 2).
// InvalidArgument on bad options; evaluator errors pass through.
StatusOr<SuccessExamples> CollectSuccessExamples(
    const proto::RunConfig& config, const proto::WeightsUpdate& weights,
    int extra_inputs, const SuccessFitOptions& options);

// Trains `net` (a success network taking examples.extra_inputs side values)
// on examples of episodes below the holdout cut and keeps the best epoch's
// parameters (see above). Fills the report's example counts, epochs and
// epoch_kept. InvalidArgument on bad options, mismatched examples, a
// holdout that leaves no training episode, or a non-finite loss.
Status TrainSuccessNetwork(const SuccessExamples& examples,
                           const SuccessFitOptions& options, nn::Network* net,
                           SuccessFitReport* report);

// The whole refit: reads the learner checkpoint at `in` (config: its run's
// configuration), collects, trains and writes `out`, a learner checkpoint
// equal to `in` except for the success network's weights (online and
// target both the refitted ones; its Adam state is kept) and
// header.success_fit.
// FailedPrecondition when `in` has no success network; file errors pass
// through. Memory: the states, about 37 KB each at 4 x 96 x 96 (1.8 MB per
// 1000-frame episode at stride 5), twice that while they are merged.
//
// To serve the refitted network, resume a cluster from `out` with a learner
// that does not train (the README's explain recipe): a learner that trains
// S goes on from the refitted weights by TD.
StatusOr<SuccessFitReport> RefitSuccessCheckpoint(
    const proto::RunConfig& config, const std::string& in,
    const std::string& out, const SuccessFitOptions& options);

}  // namespace xgdrl::eval

#endif  // XGDRL_EVAL_SUCCESS_FIT_H_
