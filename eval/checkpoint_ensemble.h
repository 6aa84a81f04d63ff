// A Q ensemble of learner checkpoints of one run: the first checkpoint as
// it is (its Q, P and success networks, Adam state, header, recorded
// RunConfig), with the online Q-networks of the others as its q_ensemble,
// so a policy built from it acts on the mean of all their Q-values
// (agent::LocalPolicy). Unlike AverageCheckpoints (one network of averaged
// parameters), every member keeps its own parameters: the mean is taken of
// the outputs. A member's own ensemble is not carried over.
//
// Errors: file errors as nn::ReadLearnerCheckpointFile (NotFound, DataLoss);
// InvalidArgument for no input, a member whose Q architecture differs from
// the first's or whose tensors do not make a network, more than
// nn::kMaxQEnsembleMembers + 1 checkpoints, or networks that would not fit
// in one WeightsUpdate (transport::kMaxWeightsMessageBytes). Blocking file
// I/O; thread-safe.
#ifndef XGDRL_EVAL_CHECKPOINT_ENSEMBLE_H_
#define XGDRL_EVAL_CHECKPOINT_ENSEMBLE_H_

#include <string>
#include <vector>

#include "common/status.h"
#include "nn/io/learner_checkpoint_file.h"

namespace xgdrl::eval {

StatusOr<nn::LearnerCheckpointFile> EnsembleCheckpoints(
    const std::vector<std::string>& paths);

// EnsembleCheckpoints, written to `out` (atomically).
Status WriteEnsembleCheckpoint(const std::vector<std::string>& paths,
                               const std::string& out);

}  // namespace xgdrl::eval

#endif  // XGDRL_EVAL_CHECKPOINT_ENSEMBLE_H_
