// The networks a learner checkpoint holds (learner/checkpoint.h), as the
// WeightsUpdate an actor-side actor::LocalPolicy installs: the online Q and
// (if the checkpoint has one) the online P network.
//
// The architecture comes from a RunConfig (env frame_stack / frame_size /
// num_actions and learner.train_p must be the training run's): the one the
// checkpoint records (CheckpointRunConfig) or one the caller supplies.
// Blocking file I/O; thread-safe (no shared state).
#ifndef XGDRL_EVAL_CHECKPOINT_WEIGHTS_H_
#define XGDRL_EVAL_CHECKPOINT_WEIGHTS_H_

#include <string>

#include "common/status.h"
#include "proto/config.pb.h"
#include "proto/wire.pb.h"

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

// Errors of learner::LoadLearnerCheckpoint pass through, with the path; a
// P-network mismatch names the learner.train_p override that fixes it.
StatusOr<CheckpointWeights> LoadCheckpointWeights(
    const proto::RunConfig& config, const std::string& path);

}  // namespace xgdrl::eval

#endif  // XGDRL_EVAL_CHECKPOINT_WEIGHTS_H_
