// The networks a learner checkpoint holds (nn/io/learner_checkpoint_file.h),
// as the WeightsUpdate an actor-side agent::LocalPolicy installs: the online
// Q and, if the checkpoint has them, the online P and success networks and
// the Q ensemble's further members. No trainer is built: the weights are
// read as stored.
//
// The RunConfig (the one the checkpoint records, CheckpointRunConfig, or
// one the caller supplies) must agree with the checkpoint on
// learner.train_p and on the state and action set of Q (env frame_stack,
// frame_size, num_actions).
// Blocking file I/O; thread-safe (no shared state).
#ifndef XGDRL_EVAL_CHECKPOINT_WEIGHTS_H_
#define XGDRL_EVAL_CHECKPOINT_WEIGHTS_H_

#include <string>

#include "common/status.h"
#include "proto/config.pb.h"
#include "proto/wire.pb.h"
#include "transport/config_loader.h"

namespace xgdrl::eval {

struct CheckpointWeights {
  proto::LearnerCheckpointHeader header;
  // version = max(1, header.weights_version): a fresh LocalPolicy holds
  // version 0 and would skip a version-0 update.
  proto::WeightsUpdate weights;
};

// The RunConfig the learner recorded in the checkpoint. FailedPrecondition
// for checkpoints written before the learner recorded it (the caller must
// then supply the run's config); file errors as LoadLearnerCheckpoint.
StatusOr<proto::RunConfig> CheckpointRunConfig(const std::string& path);

// The configuration a tool that reads `checkpoint` runs with: the one the
// checkpoint records with --set applied, or --config FILE (then --set) when
// given. A configuration the user must fix (bad --config or --set, none
// recorded, an invalid env section) is InvalidArgument, whatever its
// cause; an unreadable or corrupt checkpoint keeps its own code.
StatusOr<proto::RunConfig> ToolRunConfig(
    const transport::ConfigFlags& config_flags, const std::string& checkpoint);

// File errors (NotFound, DataLoss) with the path; FailedPrecondition for a
// disagreement with config (a P-network mismatch names the learner.train_p
// override that fixes it).
StatusOr<CheckpointWeights> LoadCheckpointWeights(
    const proto::RunConfig& config, const std::string& path);

}  // namespace xgdrl::eval

#endif  // XGDRL_EVAL_CHECKPOINT_WEIGHTS_H_
